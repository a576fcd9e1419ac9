"""Metrics: action recognition (IKEA ASM protocol), segmentation, and plan comparison."""
