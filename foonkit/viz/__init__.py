"""Pictures and recordings: plan drawings computed by foonkit (``layout``, ``svg``, ``html``),
rerun recordings of plans, recordings, detections, programs and traces (``rerun``), and the
main job's report page (``report``). Import what you use from its modules."""
