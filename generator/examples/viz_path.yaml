# Mech-Viz: write property config 1, read config 2, set index step 3 to 5 and branch step 1 to
# exit 2, then follow the 25-waypoint path (205) and the DO list (206); stop Viz afterwards.
arcsmm: 1
name: viz_depalletize
kind: viz_path
cycles: 0
vision_system: {host: 192.168.10.20}
viz:
  send_pose: current_position
  set_properties: [1]
  read_properties: [2]
  index: {step_id: 3, index: 5}
  branch: {step_id: 1, exit: 2}
  path_pose: joints
  stop_after: true
  do_list: {block_num: 2}
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
  blend_mm: 20
on_error: {policy: retry, retries: 3, delay_s: 2}
on_empty: {policy: retry, delay_s: 5}
