# A small depalletizing cell: the default scene of `arcsmm serve` and `arcsmm demo`.
# Mech-Vision project 1 finds seven boxes on a pallet (two layers: six below, one loose on top);
# project 2 plans a path to the pallet; Mech-Viz plans a six-waypoint pick with a Vision Move.
# Format reference: docs/scenes.md.
name: demo
description: Depalletizing cell — 7 boxes on a pallet 0.75 m in front of the robot, one gripper with two tools.
max_per_reply: 20
euler: sxyz
system_status: {vision_open: true, viz_open: true, cameras_ok: true}

projects:
  1:
    name: box-locating
    recipes: [1, 2, 3]            # 1: 400x300x200 cartons, 2: 600x400x300, 3: mixed
    read_object_dimensions: true  # 501 sets the carton size
    output: vision_points
    notify: 2001                  # the Notify step reports "capture done"
    results:
      # Poses as Mech-Vision holds them (box top centre, Z up); sent flipped about X (Z down).
      # label 1 = carton, 2 = loose carton on top; tool 1 = four-cup gripper, 2 = two-cup gripper.
      objects:
        - {pose: [650, -200, 310, 1, 0, 0, 0], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [650, 0, 310, 0.707107, 0, 0, 0.707107], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [650, 200, 310, 0.99981, 0.017452, -0.008725, 0.000152], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [850, -200, 310, 0.707107, 0, 0, -0.707107], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [850, 0, 310, 0.9238, -0.012093, -0.005009, 0.382651], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [850, 200, 310, 0, -0.008727, 0, 0.999962], label: 1, tool_id: 1, speed: 80, custom: {size: [400, 300, 200]}}
        - {pose: [750, -100, 510, 0.965926, 0, 0, 0.258819], label: 2, tool_id: 2, speed: 60, custom: {size: [400, 300, 200]}}
  2:
    name: pallet-path
    output: path_planning         # a Path Planning step: 105/111 work
    results:
      do_list: [0, 1]             # suction zones 0 and 1 on
      path:
        - {joints: [0, -20, 100, -10, 90, 0], tcp: [450, 0, 650, 180, 0, 180], motion_type: 1, tool_id: 1, speed: 80}
        - {joints: [12, -8, 110, -12, 90, 12], tcp: [650, -200, 450, 180, 0, 180], motion_type: 2, tool_id: 1, speed: 50}
        - {joints: [12, -2, 118, -26, 90, 12], tcp: [650, -200, 310, 180, 0, 180], motion_type: 2, tool_id: 1, speed: 20,
           label: 1, vision_move: true,
           plan: [1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 20, 0, 0, 400, 300, 200],
           custom: {layer: [1]}}
        - {joints: [0, -20, 100, -10, 90, 0], tcp: [450, 0, 650, 180, 0, 180], motion_type: 1, tool_id: 1, speed: 80}

viz:
  auto_load: true
  branch_steps: {1: 3}            # "which conveyor": exits 1-3
  index_steps: {2: 6}             # "which box of the layer": indexes 1-6
  property_config: |
    # write IDs: slow down / speed up the approach; read ID 3: current approach speed
    write,1,4,speed,30
    write,1,4,acc,20
    write,2,4,speed,80
    write,2,4,acc,60
    read,3,4,speed
    read,4,4,acc
  notify: 3001                    # a Notify step in the Viz project: "path planned"
  results:
    do_list: [0, 1, 2, 3]
    path:
      - {joints: [0, -20, 100, -10, 90, 0], tcp: [450, 0, 650, 180, 0, 180], motion_type: 1, tool_id: 1, speed: 100}
      - {joints: [14, -10, 108, -8, 90, 14], tcp: [650, -150, 500, 180, 0, 180], motion_type: 1, tool_id: 1, speed: 80}
      - {joints: [14, -4, 116, -22, 90, 14], tcp: [650, -150, 360, 180, 0, 180], motion_type: 2, tool_id: 1, speed: 40}
      - {joints: [14, -2, 118, -26, 90, 14], tcp: [650, -150, 310, 180, 0, 180], motion_type: 2, tool_id: 1, speed: 15,
         label: 1, vision_move: true,
         plan: [1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 3, 0, 0, 20, 0, 0, 400, 300, 200],
         custom: {grip_zone: [0, 1]}}
      - {joints: [14, -10, 108, -8, 90, 14], tcp: [650, -150, 500, 180, 0, 180], motion_type: 2, tool_id: 1, speed: 40}
      - {joints: [-80, -15, 95, -10, 90, -80], tcp: [-100, -700, 600, 180, 0, 90], motion_type: 1, tool_id: 1, speed: 100}

calibration:
  points:
    - {flange: [500, 0, 600, 180, 0, 180], joints: [0, -15, 95, 20, 90, 0]}
    - {flange: [600, 150, 550, 175, 5, 170], joints: [14, -10, 100, 22, 85, 14]}
    - {flange: [600, -150, 550, 185, -5, 190], joints: [-14, -10, 100, 18, 95, -14]}
    - {flange: [450, 0, 700, 180, 10, 180], joints: [0, -25, 90, 15, 80, 0]}

# No injected errors in the demo; see docs/scenes.md "Error injection", e.g.
#   errors: [{command: 101, project: 1, run: 3, status: 1023}]
