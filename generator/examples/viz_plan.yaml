# Mech-Viz path with plan data (210 format 4: tool pose + plan + custom).
arcsmm: 1
name: viz_plan_pick
kind: viz_plan
vision_system: {host: 192.168.10.20}
viz:
  send_pose: predefined_jps
  predefined_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  plan_format: 4
  stop_before: true
  notify: true
  branch: {step_id: 1, exit: 1}
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  place_jps_deg: [90.0, -10.0, 85.0, 5.0, 90.0, 0.0]
  tcp_offset_mm_deg: [0.0, 0.0, 150.0, 0.0, 0.0, 0.0]
  gripper: {do: 3, settle_s: 0.5}
on_empty: {policy: skip_cycle}
