# Pick every part Mech-Vision project 1 finds (the certification fixture: 45 points, 3 batches of 102).
arcsmm: 1
name: pick_parts
kind: vision_pick
profile: "2.2"
cycles: 1
description: "Bin picking, Mech-Vision project 1"
vision_system:
  host: 192.168.10.20
  port: 50000
  timeout_s: 10
vision:
  project_id: 1
  recipe_id: 1
  box_size_mm: [120.0, 80.0, 40.0]
  expected_points: 0
  send_pose: current_position
  notify: true
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  place_jps_deg: [90.0, -10.0, 85.0, 5.0, 90.0, 0.0]
  approach_mm: 80
  tcp_offset_mm_deg: [0.0, 0.0, 150.0, 0.0, 0.0, 0.0]
  speed: {joint_deg_s: 60, joint_deg_s2: 120, linear_mm_s: 250, linear_mm_s2: 1000}
  blend_mm: 5
  gripper: {do: 0, settle_s: 0.3}
label_names:
  - {label: 1, name: "part #1"}
on_error: {policy: retry, retries: 2, delay_s: 1.0}
on_empty: {policy: end}
