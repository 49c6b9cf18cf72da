# Automatic hand-eye calibration (701 loop), joint moves, 2 s settle at every point.
arcsmm: 1
name: hand_eye_calibration
kind: calibration
vision_system: {host: 192.168.10.20}
calibration: {move_type: joint, wait_s: 2}
robot:
  capture_jps_deg: [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
