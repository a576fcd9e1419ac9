# Domain: IKEA Lack side table (top and four screw-in legs)
# Object classes and the leg / table-top vocabulary are fixed across foonkit (see README);
# effects list the canonical step first, then irregular steps real demonstrations show.
schema_version: "1.0"
kind: domain
name: ikea_lack_side_table
description: IKEA Lack side table (top and four screw-in legs)
dataset: ikea_asm
furniture: Lack_Side_Table
fps: 25
min_frames: 8
anchor: table_top
objects:
  table_top:
    count: 1
    description: "the table top; lies upright on the bench at the start (or already upside down)"
    states:
      - {label: upright}
      - {label: upside down}
    initial: [upright, upside down]
  leg:
    count: 4
    description: "a screw-in leg (leg#1..leg#4)"
    states:
      - {label: free}
      - {label: in hand}
      - {label: aligned, related: table_top}
      - {label: inserted, related: table_top}
      - {label: attached, related: table_top}
    initial: [free]
actions:
  flip_top:
    description: "turn the bare table top over (a second flip turns it back)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upright: upside down, upside down: upright}
    primitive: flip
    min_frames: 10
  pick_up:
    description: "take a part from the bench"
    roles: {part: [leg]}
    moving: [part]
    effects:
      part: {free: in hand, in hand: in hand, inserted: in hand}
    primitive: pick
    min_frames: 6
  lay_down:
    description: "put a held part back on the bench (a leg taken out again counts too)"
    roles: {part: [leg]}
    moving: [part]
    effects:
      part: {in hand: free, aligned: free, inserted: free}
    primitive: place
    min_frames: 6
  align:
    description: "put the leg's screw on the table top's thread; the top must be upside down"
    roles: {part: [leg], base: [table_top]}
    moving: [part]
    requires:
      base: [upside down]
    effects:
      part: {in hand: aligned, free: aligned, inserted: aligned}
    primitive: align
    min_frames: 6
  spin:
    description: "screw the leg in by spinning it (spun again after a pause: unchanged)"
    roles: {part: [leg], base: [table_top]}
    moving: [part]
    effects:
      part: {aligned: inserted, in hand: inserted, free: inserted, inserted: inserted, attached: attached}
    primitive: screw
    min_frames: 10
  tighten:
    description: "tighten the inserted leg by hand (tightened again: unchanged)"
    roles: {part: [leg], base: [table_top]}
    moving: [part]
    effects:
      part: {inserted: attached, aligned: attached, in hand: attached, free: attached, attached: attached}
    primitive: tighten
    min_frames: 8
  flip_table:
    description: "turn the table over onto its legs (or back)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upside down: upright, upright: upside down}
    primitive: flip
    min_frames: 10
  rotate:
    description: "turn the table about the vertical to reach another corner (no state change)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upright: upright, upside down: upside down}
    primitive: rotate
    min_frames: 6
  push:
    description: "slide the table or top across the floor (no state change)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upright: upright, upside down: upside down}
    primitive: push
    min_frames: 6
  lift:
    description: "lift the table top (no state change)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upright: upright, upside down: upside down}
    primitive: pick
    min_frames: 6
  put_down:
    description: "put the table top down (no state change)"
    roles: {part: [table_top]}
    moving: [part]
    effects:
      part: {upright: upright, upside down: upside down}
    primitive: place
    min_frames: 6
labels:
  flip table top: {action: flip_top, roles: {part: table_top}}
  pick up leg: {action: pick_up, roles: {part: leg}}
  align leg screw with table thread: {action: align, roles: {part: leg, base: table_top}}
  spin leg: {action: spin, roles: {part: leg, base: table_top}}
  tighten leg: {action: tighten, roles: {part: leg, base: table_top}}
  lay down leg: {action: lay_down, roles: {part: leg}}
  flip table: {action: flip_table, roles: {part: table_top}}
  rotate table: {action: rotate, roles: {part: table_top}}
  push table: {action: push, roles: {part: table_top}}
  push table top: {action: push, roles: {part: table_top}}
  pick up table top: {action: lift, roles: {part: table_top}}
  lay down table top: {action: put_down, roles: {part: table_top}}

background: [NA, other]
foreign:
  - align side panel holes with front panel dowels
  - attach drawer back panel
  - attach drawer side panel
  - attach shelf to table
  - flip shelf
  - insert drawer pin
  - lay down back panel
  - lay down bottom panel
  - lay down front panel
  - lay down shelf
  - lay down side panel
  - pick up back panel
  - pick up bottom panel
  - pick up front panel
  - pick up pin
  - pick up shelf
  - pick up side panel
  - position the drawer right side up
  - slide bottom of drawer
