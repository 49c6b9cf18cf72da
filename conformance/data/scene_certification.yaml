# The certification fixture of spec/certification.md, as a ready scene (`arcsmm serve --scene certification`).
# Everything the fixture prescribes (codes, counts, flags, labels, positions, lists, values, states) is here
# exactly; the pose values are free (finite and plausible: boxes on a table 1 m in front of the robot).
# docs/scenes.md, "Building the certification fixture", says how to build the same in Mech-Vision / Mech-Viz.
name: certification
description: The certification fixture (spec/certification.md); cases rely on nothing else.
max_per_reply: 20
euler: sxyz
system_status: {vision_open: true, viz_open: true, cameras_ok: true}

projects:
  1:
    name: cert-vision-points
    recipes: [1, 2]
    read_object_dimensions: true
    output: vision_points
    notify: 1001            # the Notify step sends 1001 after each run of project 1 only
    results:
      # 45 vision points, labels 1..45 in order; tool ID 0 (>= 2.1) / speed 100 (<= 2.0) as the 8th value;
      # custom ports a (3 values) and b (4 values): 7 elements per point for 110.
      objects:
        - {pose: [800, -240, 120, 0.92388, 0, 0, -0.382683], label: 1, tool_id: 0, speed: 100, custom: {a: [1, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, -180, 120, 0.948324, 0, 0, -0.317305], label: 2, tool_id: 0, speed: 100, custom: {a: [2, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, -120, 120, 0.968148, 0, 0, -0.25038], label: 3, tool_id: 0, speed: 100, custom: {a: [3, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, -60, 120, 0.983255, 0, 0, -0.182236], label: 4, tool_id: 0, speed: 100, custom: {a: [4, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, 0, 120, 0.993572, 0, 0, -0.113203], label: 5, tool_id: 0, speed: 100, custom: {a: [5, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, 60, 120, 0.999048, 0, 0, -0.043619], label: 6, tool_id: 0, speed: 100, custom: {a: [6, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, 120, 120, 0.999657, 0, 0, 0.026177], label: 7, tool_id: 0, speed: 100, custom: {a: [7, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, 180, 120, 0.995396, 0, 0, 0.095846], label: 8, tool_id: 0, speed: 100, custom: {a: [8, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [800, 240, 120, 0.986286, 0, 0, 0.165048], label: 9, tool_id: 0, speed: 100, custom: {a: [9, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, -240, 120, 0.97237, 0, 0, 0.233445], label: 10, tool_id: 0, speed: 100, custom: {a: [10, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, -180, 120, 0.953717, 0, 0, 0.300706], label: 11, tool_id: 0, speed: 100, custom: {a: [11, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, -120, 120, 0.930418, 0, 0, 0.366501], label: 12, tool_id: 0, speed: 100, custom: {a: [12, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, -60, 120, 0.942641, 0, 0, -0.333807], label: 13, tool_id: 0, speed: 100, custom: {a: [13, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, 0, 120, 0.96363, 0, 0, -0.267238], label: 14, tool_id: 0, speed: 100, custom: {a: [14, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, 60, 120, 0.979925, 0, 0, -0.199368], label: 15, tool_id: 0, speed: 100, custom: {a: [15, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, 120, 120, 0.991445, 0, 0, -0.130526], label: 16, tool_id: 0, speed: 100, custom: {a: [16, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, 180, 120, 0.998135, 0, 0, -0.061049], label: 17, tool_id: 0, speed: 100, custom: {a: [17, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [860, 240, 120, 0.999962, 0, 0, 0.008727], label: 18, tool_id: 0, speed: 100, custom: {a: [18, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, -240, 120, 0.996917, 0, 0, 0.078459], label: 19, tool_id: 0, speed: 100, custom: {a: [19, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, -180, 120, 0.989016, 0, 0, 0.147809], label: 20, tool_id: 0, speed: 100, custom: {a: [20, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, -120, 120, 0.976296, 0, 0, 0.21644], label: 21, tool_id: 0, speed: 100, custom: {a: [21, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, -60, 120, 0.95882, 0, 0, 0.284015], label: 22, tool_id: 0, speed: 100, custom: {a: [22, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, 0, 120, 0.936672, 0, 0, 0.350207], label: 23, tool_id: 0, speed: 100, custom: {a: [23, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, 60, 120, 0.936672, 0, 0, -0.350207], label: 24, tool_id: 0, speed: 100, custom: {a: [24, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, 120, 120, 0.95882, 0, 0, -0.284015], label: 25, tool_id: 0, speed: 100, custom: {a: [25, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, 180, 120, 0.976296, 0, 0, -0.21644], label: 26, tool_id: 0, speed: 100, custom: {a: [26, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [920, 240, 120, 0.989016, 0, 0, -0.147809], label: 27, tool_id: 0, speed: 100, custom: {a: [27, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, -240, 120, 0.996917, 0, 0, -0.078459], label: 28, tool_id: 0, speed: 100, custom: {a: [28, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, -180, 120, 0.999962, 0, 0, -0.008727], label: 29, tool_id: 0, speed: 100, custom: {a: [29, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, -120, 120, 0.998135, 0, 0, 0.061049], label: 30, tool_id: 0, speed: 100, custom: {a: [30, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, -60, 120, 0.991445, 0, 0, 0.130526], label: 31, tool_id: 0, speed: 100, custom: {a: [31, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, 0, 120, 0.979925, 0, 0, 0.199368], label: 32, tool_id: 0, speed: 100, custom: {a: [32, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, 60, 120, 0.96363, 0, 0, 0.267238], label: 33, tool_id: 0, speed: 100, custom: {a: [33, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, 120, 120, 0.942641, 0, 0, 0.333807], label: 34, tool_id: 0, speed: 100, custom: {a: [34, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, 180, 120, 0.930418, 0, 0, -0.366501], label: 35, tool_id: 0, speed: 100, custom: {a: [35, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [980, 240, 120, 0.953717, 0, 0, -0.300706], label: 36, tool_id: 0, speed: 100, custom: {a: [36, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, -240, 120, 0.97237, 0, 0, -0.233445], label: 37, tool_id: 0, speed: 100, custom: {a: [37, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, -180, 120, 0.986286, 0, 0, -0.165048], label: 38, tool_id: 0, speed: 100, custom: {a: [38, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, -120, 120, 0.995396, 0, 0, -0.095846], label: 39, tool_id: 0, speed: 100, custom: {a: [39, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, -60, 120, 0.999657, 0, 0, -0.026177], label: 40, tool_id: 0, speed: 100, custom: {a: [40, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, 0, 120, 0.999048, 0, 0, 0.043619], label: 41, tool_id: 0, speed: 100, custom: {a: [41, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, 60, 120, 0.993572, 0, 0, 0.113203], label: 42, tool_id: 0, speed: 100, custom: {a: [42, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, 120, 120, 0.983255, 0, 0, 0.182236], label: 43, tool_id: 0, speed: 100, custom: {a: [43, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, 180, 120, 0.968148, 0, 0, 0.25038], label: 44, tool_id: 0, speed: 100, custom: {a: [44, 0.5, 1.5], b: [10, 20, 30, 40]}}
        - {pose: [1040, 240, 120, 0.948324, 0, 0, 0.317305], label: 45, tool_id: 0, speed: 100, custom: {a: [45, 0.5, 1.5], b: [10, 20, 30, 40]}}
  2:
    name: cert-no-result
    output: vision_points
    results: {objects: []}   # every run yields 0 vision points: 102 answers 1002
  3:
    name: cert-path-planning
    output: path_planning
    results:
      do_list: [1, 3, 5, 6]  # then -1 up to 64 entries
      path:                  # 5 waypoints; the 3rd is the Vision Move
        - {joints: [0, -10, 90, -10, 90, 0], tcp: [400, 0, 500, 180, 0, 180], motion_type: 1, tool_id: 0, speed: 50, label: 0}
        - {joints: [10, -5, 95, -5, 90, 10], tcp: [600, 100, 400, 180, 0, 170], motion_type: 1, tool_id: 0, speed: 50, label: 0}
        - {joints: [15, 0, 100, -10, 90, 15], tcp: [800, 120, 130, 180, 0, 165], motion_type: 2, tool_id: 0, speed: 20, label: 3, vision_move: true,
           plan: [3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 25, 0, 0, 300, 200, 150],
           custom: {grip: [1], offset: [12.5]}}
        - {joints: [10, -5, 95, -5, 90, 10], tcp: [600, 100, 400, 180, 0, 170], motion_type: 1, tool_id: 0, speed: 50, label: 0}
        - {joints: [0, -10, 90, -10, 90, 0], tcp: [400, 0, 500, 180, 0, 180], motion_type: 1, tool_id: 0, speed: 50, label: 0}

viz:
  auto_load: true
  branch_steps: {1: 2}       # branch step 1 with exits 1-2 (203,1,N selects port N-1)
  index_steps: {3: 10}       # index step 3 with indexes 1-10 (204,3,N sets index N-1)
  property_config: |
    # the property_config text of the fixture (207 on ID 2 answers 50, as written in the file)
    write,1,3,speed,50
    read,2,3,speed
  results:
    do_list: [2, 4]          # then -1 up to 64 entries
    path:                    # 25 waypoints; the Vision Move at position 3
      - {joints: [-30, -20, 80, -15, 90, -30], tcp: [300, -300, 450, 180, 0, 180], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-27.5, -19.6, 80.5, -15, 90, -27.5], tcp: [310, -275, 450, 180, 0, 178], motion_type: 2, tool_id: 0, speed: 80, label: 0}
      - {joints: [-25, -19.2, 81, -15, 90, -25], tcp: [320, -250, 350, 180, 0, 176], motion_type: 2, tool_id: 0, speed: 30, label: 5, vision_move: true,
           plan: [5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 2, 0, 0, 30, 1, 0, 400, 300, 200],
           custom: {grip: [2], offset: [-7.5]}}
      - {joints: [-22.5, -18.8, 81.5, -15, 90, -22.5], tcp: [330, -225, 450, 180, 0, 174], motion_type: 2, tool_id: 0, speed: 80, label: 0}
      - {joints: [-20, -18.4, 82, -15, 90, -20], tcp: [340, -200, 450, 180, 0, 172], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-17.5, -18, 82.5, -15, 90, -17.5], tcp: [350, -175, 450, 180, 0, 170], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-15, -17.6, 83, -15, 90, -15], tcp: [360, -150, 450, 180, 0, 168], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-12.5, -17.2, 83.5, -15, 90, -12.5], tcp: [370, -125, 450, 180, 0, 166], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-10, -16.8, 84, -15, 90, -10], tcp: [380, -100, 450, 180, 0, 164], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-7.5, -16.4, 84.5, -15, 90, -7.5], tcp: [390, -75, 450, 180, 0, 162], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-5, -16, 85, -15, 90, -5], tcp: [400, -50, 450, 180, 0, 160], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [-2.5, -15.6, 85.5, -15, 90, -2.5], tcp: [410, -25, 450, 180, 0, 158], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [0, -15.2, 86, -15, 90, 0], tcp: [420, 0, 450, 180, 0, 156], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [2.5, -14.8, 86.5, -15, 90, 2.5], tcp: [430, 25, 450, 180, 0, 154], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [5, -14.4, 87, -15, 90, 5], tcp: [440, 50, 450, 180, 0, 152], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [7.5, -14, 87.5, -15, 90, 7.5], tcp: [450, 75, 450, 180, 0, 150], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [10, -13.6, 88, -15, 90, 10], tcp: [460, 100, 450, 180, 0, 148], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [12.5, -13.2, 88.5, -15, 90, 12.5], tcp: [470, 125, 450, 180, 0, 146], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [15, -12.8, 89, -15, 90, 15], tcp: [480, 150, 450, 180, 0, 144], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [17.5, -12.4, 89.5, -15, 90, 17.5], tcp: [490, 175, 450, 180, 0, 142], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [20, -12, 90, -15, 90, 20], tcp: [500, 200, 450, 180, 0, 140], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [22.5, -11.6, 90.5, -15, 90, 22.5], tcp: [510, 225, 450, 180, 0, 138], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [25, -11.2, 91, -15, 90, 25], tcp: [520, 250, 450, 180, 0, 136], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [27.5, -10.8, 91.5, -15, 90, 27.5], tcp: [530, 275, 450, 180, 0, 134], motion_type: 1, tool_id: 0, speed: 80, label: 0}
      - {joints: [30, -10.4, 92, -15, 90, 30], tcp: [540, 300, 450, 180, 0, 132], motion_type: 1, tool_id: 0, speed: 80, label: 0}

calibration:
  points:                    # 3 points, then calibState 1 with zeros
    - {flange: [500, 0, 600, 180, 0, 180], joints: [0, -15, 95, 20, 90, 0]}
    - {flange: [550, 100, 550, 175, 5, 170], joints: [10, -12, 100, 22, 85, 10]}
    - {flange: [450, -100, 650, 185, -5, 190], joints: [-10, -18, 88, 18, 95, -10]}
