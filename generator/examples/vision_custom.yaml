# Pick with custom data (110): project 1 sends 7 custom values per point (ports a and b).
arcsmm: 1
name: pick_custom
kind: vision_custom
vision_system: {host: 192.168.10.20}
vision:
  project_id: 1
  send_pose: current_flange_pose
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  place_jps_deg: [90.0, -10.0, 85.0, 5.0, 90.0, 0.0]
  approach_mm: 60
  gripper: {do: 1}
on_error: {policy: skip_cycle, delay_s: 0.5}
on_empty: {policy: retry, retries: 3, delay_s: 2}
