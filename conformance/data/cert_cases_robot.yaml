# Robot-side certification cases (spec/certification.md): arcsmm loads a library implementing
# protocol.md §8 into its simulated ARCS runtime and plays the vision system — the reference model of
# the certification fixture, plus the scripted faults below. This file is data: cert_catalog.py loads
# it (profile placeholders in `call` / `sends`), certify_library.py runs it. IDs are stable: change a
# case's meaning => give it a new ID.
#
# Every case starts with mm_init_socket("192.168.10.20", 50000, <timeout>) and mm_open_socket()
# (unless `robot: {connect: false}`), with the global MM_PROFILE set to the profile. A step is
#   call: LUA            one library call (a single expression)
# with optional expectations, each judged on the library alone:
#   sends: [TEXT, ...]   exactly these requests during the call, compared as parsed messages (integers
#                        exactly, floats within 0.001); a TEXT ending in ",*" compares only the fields
#                        before it. Placeholders: {joints_deg} / {flange} the robot's current joints
#                        (deg) / flange pose (mm, deg) from `robot.joints` (rad), {block} ",1" where
#                        106/206 carry blockNum, plus cert_catalog's {z6}.
#   requests: N          the number of requests sent during the call (when `sends` would be long)
#   status: N | unchanged   g_mm_status when the call returns (unchanged: as before the call)
#   waits: [LO, HI]      the call returns after LO..HI simulated seconds (a receive timeout)
#   returns: [V, ...]    the returned values: a number, null (nil), any (not nil), tool (the fixture's
#                        tool ID 0 in profiles >= 2.1, any integer in <= 2.0), [..] a table of exactly
#                        those values, {len: N, head: [..]} a table of N values starting so
#   rule: ID             the rule a mismatch of this step violates (default: see cert_library_judge.py)
#   harness: [ID, ...]   rules that would judge arcsmm's own calling sequence in this step (e.g. an
#                        index out of range on purpose): the generic checker's findings of them are
#                        not counted against the library
# Case setup: `faults` (what the vision system does instead of answering; see cert_library_peer.py:
# {cmd: CMD, do: error|reply|silence|late|close|short|slow, nth: N|all, code:, text:, local:, then:,
# delay:}), `robot` ({joints: [rad x6], connect: false, target: closed, earlier_program: connected:
# first a program that loads the library, connects and ends without mm_close_socket, in the same
# runtime}), `timeout` (the library's
# receive timeout in simulated seconds, default 2), `controllers` ({AXIS: [READING, ...]}: the
# controller variants the case is written for, conformance/arcs/variants.py; default all).
# Every case runs once per controller variant (certify --controller), as CASE@VARIANT.
version: "1.0"

cases:
  # ------------------------------------------------------------------ connection
  - id: robot/mm_open_socket/connect
    description: mm_init_socket and mm_open_socket send nothing; the first command goes out on the connection
    rules: [STS-007, FRM-005]
    robot: {connect: false}
    steps:
      - {call: 'mm_init_socket("192.168.10.20", 50000, 2)', sends: []}
      - {call: 'mm_open_socket()', sends: []}
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}

  - id: robot/mm_open_socket/refused
    description: a connect the controller reports as failed (-1 or a Lua error) sets 3099 at once; a command without a connection sets 3099 and sends nothing
    rules: [STS-007]
    robot: {connect: false, target: closed}
    controllers: {open_failure: [code, error]}
    steps:
      - {call: 'mm_init_socket("192.168.10.20", 50000, 2)'}
      - {call: 'mm_open_socket()', status: 3099}
      - {call: 'mm_start_vision(1, 0, 0)', status: 3099, returns: []}

  - id: robot/mm_open_socket/refused-unseen
    description: a connect that fails where the controller shows nothing leaves g_mm_status alone; the first command reaches nobody and sets 3099 at its timeout
    rules: [STS-007]
    robot: {connect: false, target: closed}
    controllers: {open_failure: [silent]}
    steps:
      - {call: 'mm_init_socket("192.168.10.20", 50000, 2)'}
      - {call: 'mm_open_socket()', status: unchanged}
      - {call: 'mm_start_vision(1, 0, 0)', sends: [], status: 3099, returns: [], waits: [2, 3]}

  # ------------------------------------------------------------------ the controller API (arcs-api.md)
  - id: robot/arcs-api/polled-reply
    description: a reply that is not there at the first read is polled for with sched.sleep and read through the named variable, cleared before every read (a controller may keep the old text)
    rules: [STS-007]
    faults: [{cmd: 102, do: slow}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}
      - {call: 'mm_get_vis_data(1)', status: 1100, returns: [any], rule: STS-007}

  - id: robot/arcs-api/left-open-by-an-earlier-program
    description: an earlier program on the same controller connected with the library and ended without mm_close_socket, so the socket name may still be open; the library closes the name before it opens it, and its commands reach the vision system (arcs-api.md §3.8)
    rules: [STS-007]
    robot: {earlier_program: connected}
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}

  - id: robot/mm_close_socket/not-undone
    description: after mm_close_socket a command fails with 3099 without sending; mm_open_socket reconnects
    rules: [STS-007]
    steps:
      - {call: 'mm_close_socket()', sends: []}
      - {call: 'mm_start_vision(1, 0, 0)', sends: [], status: 3099, rule: STS-007}
      - {call: 'mm_open_socket()', sends: []}
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}

  # ------------------------------------------------------------------ Mech-Vision: 101
  - id: robot/mm_start_vision/pose-type-0
    description: pose type 0 sends six zeros; g_mm_status is 1102
    rules: [VAL-002, FRM-005, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102, returns: []}

  - id: robot/mm_start_vision/expected-count
    description: pos_num_need goes out as expectedCount
    rules: [FRM-005, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 10, 0)', sends: ["101,1,10,0,{z6}"], status: 1102}

  - id: robot/mm_start_vision/pose-type-1
    description: pose type 1 sends the current joints (rad -> deg) and flange pose (m -> mm, rad -> deg)
    rules: [VAL-003, FRM-005, STS-007]
    profiles: ["1.8", "2.1", "2.2"]
    robot: {joints: [0.1, -0.2, 0.3, 3.0, 0.5, -1.0]}
    steps:
      - {call: 'mm_start_vision(1, 0, 1)', sends: ["101,1,0,1,{joints_deg},{flange}"], status: 1102}

  - id: robot/mm_start_vision/pose-type-2
    description: pose type 2 sends the current flange pose in mm and degrees
    rules: [VAL-003, FRM-005, STS-007]
    robot: {joints: [0.25, 0.1, -0.3, 2.5, -0.4, 1.2]}
    steps:
      - {call: 'mm_start_vision(1, 0, 2)', sends: ["101,1,0,2,{flange}"], status: 1102}

  - id: robot/mm_start_vision/pose-type-3
    description: pose type 3 sends the predefined joints as given (degrees)
    rules: [VAL-003, FRM-005, STS-007]
    profiles: ["1.8", "2.1", "2.2"]
    steps:
      - {call: 'mm_start_vision(1, 0, 3, {10, 20.5, -30, 0, 90, 0})', sends: ["101,1,0,3,10,20.5,-30,0,90,0"],
         status: 1102}

  - id: robot/mm_start_vision/unknown-project
    description: an error status (1011 for project 4) is left in g_mm_status
    rules: [STS-007]
    steps:
      - {call: 'mm_start_vision(4, 0, 0)', sends: ["101,4,0,0,{z6}"], status: 1011}

  # ------------------------------------------------------------------ Mech-Vision: 102 and the store
  - id: robot/mm_get_vis_data/batches
    description: the fetch loops on all-sent 0 (20 + 20 + 5) and returns the stored count 45
    rules: [IDX-011, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1", "102,1", "102,1"], status: 1100, returns: [45]}

  - id: robot/mm_get_vis_data/expected-count-10
    description: one batch with all-sent 1 ends the fetch at once (10 points)
    rules: [IDX-011, SEQ-012]
    steps:
      - {call: 'mm_start_vision(1, 10, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1"], status: 1100, returns: [10]}

  - id: robot/mm_get_vis_data/no-result
    description: a fetch answered 1002 returns 0 with g_mm_status 1002
    rules: [IDX-011, STS-007]
    steps:
      - {call: 'mm_start_vision(2, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(2)', sends: ["102,2"], status: 1002, returns: [0]}

  - id: robot/mm_get_vis_data/not-started
    description: a fetch of a project never started (1020) returns 0 with g_mm_status 1020
    rules: [IDX-011, STS-007]
    steps:
      - {call: 'mm_get_vis_data(1)', sends: ["102,1"], status: 1020, returns: [0], harness: [SEQ-001]}

  - id: robot/mm_get_vis_data/error-mid-fetch
    description: an error on the second batch ends the fetch with 0, the status, and an empty store
    rules: [IDX-011, STS-007, STS-008]
    faults: [{cmd: 102, nth: 2, do: error, code: 1015}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1", "102,1"], status: 1015, returns: [0], rule: IDX-011}
      - {call: 'mm_get_pos(1)', status: 3098, returns: [null], rule: STS-008, harness: [STS-008, IDX-006]}

  - id: robot/mm_get_vis_data/reply-cap
    description: a vision system that never says all-sent 1 is given up after 50 replies (3099, 0)
    rules: [IDX-011, STS-007]
    faults: [{cmd: 102, nth: all, do: reply, text: "102,1100,0,1,0,1.0,2.0,3.0,4.0,5.0,6.0,1,0"}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', requests: 50, status: 3099, returns: [0], rule: IDX-011}

  - id: robot/mm_get_pos/transfer
    description: index i (1-based) yields the i-th point delivered, across batch boundaries; g_mm_status unchanged
    rules: [IDX-006, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', returns: [45]}
      - {call: 'mm_get_pos(1)', sends: [], status: unchanged, returns: [{len: 6}, tool, 1]}
      - {call: 'mm_get_pos(20)', returns: [{len: 6}, tool, 20]}
      - {call: 'mm_get_pos(21)', returns: [{len: 6}, tool, 21]}
      - {call: 'mm_get_pos(45)', returns: [{len: 6}, tool, 45]}
      - {call: 'mm_get_pos(1)', returns: [{len: 6}, tool, 1]}

  - id: robot/mm_get_pos/out-of-range
    description: indexes 0 and pose_num + 1 return nil with g_mm_status 3098; a valid index still works
    rules: [IDX-006, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 10, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', returns: [10]}
      - {call: 'mm_get_pos(0)', status: 3098, returns: [null], rule: IDX-006, harness: [IDX-006]}
      - {call: 'mm_get_pos(11)', status: 3098, returns: [null], rule: IDX-006, harness: [IDX-006]}
      - {call: 'mm_get_pos(10)', status: unchanged, returns: [{len: 6}, tool, 10]}

  - id: robot/mm_get_pos/after-failed-fetch
    description: after a failed fetch the store is empty; the points of an earlier fetch are not handed out
    rules: [STS-008, STS-007]
    faults: [{cmd: 102, nth: 4, do: error, code: 1015}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', returns: [45]}
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1"], status: 1015, returns: [0], rule: IDX-011}
      - {call: 'mm_get_pos(1)', status: 3098, returns: [null], rule: STS-008, harness: [STS-008, IDX-006]}

  # ------------------------------------------------------------------ Mech-Vision: 110 / 105 / 111
  - id: robot/mm_get_dy_data/custom
    description: 110 loops one point per reply (45); mm_get_dypos returns pose, label and the 7 custom values
    rules: [IDX-011, IDX-006, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_dy_data(1)', requests: 45, status: 1100, returns: [45]}
      - {call: 'mm_get_dypos(2)', status: unchanged, returns: [{len: 6}, 2, [2, 0.5, 1.5, 10, 20, 30, 40]]}

  - id: robot/mm_get_vis_path/joints
    description: 105 with joints returns 5 and Vision Move index 3; mm_get_jps returns the joints unchanged (deg)
    rules: [IDX-011, IDX-006, STS-007]
    steps:
      - {call: 'mm_start_vision(3, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_path(3, 1)', sends: ["105,3,1"], status: 1103, returns: [5, 3]}
      - {call: 'mm_get_jps(3)', returns: [[15, 0, 100, -10, 90, 15], tool, 3]}
      - {call: 'mm_get_jps(6)', status: 3098, returns: [null], harness: [IDX-006]}

  - id: robot/mm_get_vis_path/tcp
    description: 105 with tool poses; mm_get_pos returns the pose unchanged (mm, deg)
    rules: [IDX-011, IDX-006]
    steps:
      - {call: 'mm_start_vision(3, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_path(3, 2)', sends: ["105,3,2"], status: 1103, returns: [5, 3]}
      - {call: 'mm_get_pos(2)', returns: [[600, 100, 400, 180, 0, 170], tool, 0]}

  - id: robot/mm_get_vis_path/wrong-port
    description: 105 on a project without path planning (1016) returns 0, 0
    rules: [IDX-011, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_path(1, 1)', sends: ["105,1,1"], status: 1016, returns: [0, 0]}

  - id: robot/mm_get_plan_data/vision
    description: 111 loops one waypoint per reply (5, Vision Move 3); mm_get_plan_pos returns its plan and custom data
    rules: [IDX-011, IDX-006, STS-007]
    feature: "111"
    steps:
      - {call: 'mm_start_vision(3, 0, 0)', status: 1102}
      - {call: 'mm_get_plan_data(3, 2)', sends: ["111,3,2", "111,3,2", "111,3,2", "111,3,2", "111,3,2"],
         status: 1103, returns: [5, 3]}
      - {call: 'mm_get_plan_pos(3)', returns: [[800, 120, 130, 180, 0, 165], 2, 0, 20, [1, 12.5],
                                                {len: 21, head: [3, 0, 0]}]}

  # ------------------------------------------------------------------ Mech-Viz
  - id: robot/mm_start_viz/pose-type-0
    description: 202 then 201 with pose type 0 (six zeros)
    rules: [VAL-002, FRM-005, STS-007]
    steps:
      - {call: 'mm_stop_viz()', sends: ["202"], status: 2104, returns: []}
      - {call: 'mm_start_viz(0)', sends: ["201,0,{z6}"], status: 2103, returns: []}

  - id: robot/mm_start_viz/pose-type-1
    description: 201 pose type 1 sends the current joints and flange pose in Mech-Mind units
    rules: [VAL-003, FRM-005, STS-007]
    robot: {joints: [-0.3, 0.2, 0.1, 3.1, -0.2, 0.7]}
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(1)', sends: ["201,1,{joints_deg},{flange}"], status: 2103}

  - id: robot/mm_start_viz/pose-type-2
    description: 201 pose type 2 sends the predefined joints as given
    rules: [VAL-003, FRM-005, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(2, {1, 2, 3, 4, 5, 6.25})', sends: ["201,2,1,2,3,4,5,6.25"], status: 2103}

  - id: robot/mm_get_viz_data/batches
    description: 205 loops 20 + 5 and returns 25 and Vision Move index 3; mm_get_jps(25) is the last waypoint
    rules: [IDX-011, IDX-006, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_get_viz_data(1)', sends: ["205,1", "205,1"], status: 2100, returns: [25, 3]}
      - {call: 'mm_get_jps(25)', returns: [[30, -10.4, 92, -15, 90, 30], tool, 0]}
      - {call: 'mm_get_jps(3)', returns: [[-25, -19.2, 81, -15, 90, -25], tool, 5]}

  - id: robot/mm_get_viz_data/not-running
    description: 205 while Mech-Viz is stopped (2022) returns 0, 0
    rules: [IDX-011, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_get_viz_data(1)', sends: ["205,1"], status: 2022, returns: [0, 0], harness: [SEQ-008]}

  - id: robot/mm_get_plan_data/viz
    description: 210 format 4 loops one waypoint per reply (25); mm_get_plan_pos(3) returns the plan data
    rules: [IDX-011, IDX-006, STS-007]
    feature: "210"
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_get_plan_data(0, 4)', requests: 25, status: 2100, returns: [25, 3]}
      - {call: 'mm_get_plan_pos(3)', returns: [[320, -250, 350, 180, 0, 176], 2, 0, 30, [2, -7.5],
                                                {len: 21, head: [5, 0, 0]}]}
      - {call: 'mm_get_plan_jps(1)', returns: [{len: 6}, 1, 0, 80, [], []]}

  - id: robot/mm_set_branch/set
    description: 203 sends the branch step and exit as given while Mech-Viz runs
    rules: [FRM-005, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_set_branch(1, 2)', sends: ["203,1,2"], status: 2105, returns: []}

  - id: robot/mm_set_branch/not-running
    description: 203 while Mech-Viz is stopped leaves 2019 in g_mm_status
    rules: [STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_set_branch(1, 1)', sends: ["203,1,1"], status: 2019, harness: [SEQ-006]}

  - id: robot/mm_set_index/set
    description: 204 sends the index step and index as given
    rules: [FRM-005, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_set_index(3, 4)', sends: ["204,3,4"], status: 2106}

  - id: robot/mm_set_property/set
    description: 208 with a write ID (2108); 208 with a read ID leaves 3008
    rules: [FRM-005, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_set_property(1)', sends: ["208,1"], status: 2108}
      - {call: 'mm_set_property(2)', sends: ["208,2"], status: 3008}

  - id: robot/mm_get_property/read
    description: 207 on the read ID returns the value 50; on a write ID it returns nil with 3008
    rules: [IDX-006, STS-007]
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_get_property(2)', sends: ["207,2"], status: 2109, returns: [50], rule: IDX-006}
      - {call: 'mm_get_property(1)', sends: ["207,1"], status: 3008, returns: [null], rule: IDX-006}

  # ------------------------------------------------------------------ shared: 601, 106 / 206, 701, 103, 501
  - id: robot/mm_get_notify/message
    description: 601 returns the message 1001 after project 1 ran, then 0; g_mm_status is left as it was
    rules: [STS-007, IDX-006]
    feature: "601"
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_notify()', sends: ["601"], status: unchanged, returns: [1001], rule: IDX-006}
      - {call: 'mm_get_notify()', sends: ["601"], status: unchanged, returns: [0], rule: IDX-006}

  - id: robot/mm_get_dolist/vision
    description: 106 after a completed path fetch returns the 64 entries 1, 3, 5, 6, -1...
    rules: [FRM-005, IDX-006, STS-007]
    feature: "106"
    steps:
      - {call: 'mm_start_vision(3, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_path(3, 1)', returns: [5, 3]}
      - {call: 'mm_get_dolist(3, 1)', sends: ["106,3{block}"], status: 1106,
         returns: [{len: 64, head: [1, 3, 5, 6, -1, -1]}], rule: IDX-006}

  - id: robot/mm_get_dolist/viz
    description: 206 after a completed Viz fetch returns the 64 entries 2, 4, -1...
    rules: [FRM-005, IDX-006, STS-007]
    feature: "206"
    steps:
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_get_viz_data(2)', returns: [25, 3]}
      - {call: 'mm_get_dolist(0, 1)', sends: ["206{block}"], status: 2102,
         returns: [{len: 64, head: [2, 4, -1, -1]}], rule: IDX-006}

  - id: robot/mm_get_dolist/not-ready
    description: 106 before a completed path fetch returns nil with 1008
    rules: [STS-007]
    feature: "106"
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_dolist(1, 1)', sends: ["106,1{block}"], status: 1008, returns: [null], harness: [SEQ-009]}

  - id: robot/mm_set_model/switch
    description: 103 sends the project and recipe (1107); recipes not configured leave 1013
    rules: [FRM-005, STS-007]
    steps:
      - {call: 'mm_set_model(1, 2)', sends: ["103,1,2"], status: 1107, returns: []}
      - {call: 'mm_set_model(2, 1)', sends: ["103,2,1"], status: 1013}

  - id: robot/mm_set_boxsize/set
    description: 501 sends the dimensions as given (1108); a project without the step leaves 1021
    rules: [FRM-005, STS-007]
    feature: "501"
    steps:
      - {call: 'mm_set_boxsize(1, 300, 200.5, 150)', sends: ["501,1,300,200.5,150"], status: 1108}
      - {call: 'mm_set_boxsize(2, 300, 200, 150)', sends: ["501,2,300,200,150"], status: 1021}

  - id: robot/mm_auto_calib/loop
    description: 701 starts with 0, continues with 1 after each reached point (3 points) and stops at calibState 1
    rules: [SEQ-011, STS-007]
    feature: "701"
    steps:
      - {call: 'mm_auto_calib(2, 0.1)', sends: ["701,0,*", "701,1,*", "701,1,*", "701,1,*"], status: 7101,
         rule: SEQ-011}

  # ------------------------------------------------------------------ dispatchers and short names
  - id: robot/mm_get_data/dispatch
    description: mm_get_data and mm_get_posjps dispatch by the option's full name
    rules: [IDX-011, IDX-006, STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_data("mm_get_vis_data", 1)', sends: ["102,1", "102,1", "102,1"], status: 1100, returns: [45]}
      - {call: 'mm_get_posjps("mm_get_pos", 22)', status: unchanged, returns: [{len: 6}, tool, 22]}
      - {call: 'mm_start_vision(3, 0, 0)', status: 1102}
      - {call: 'mm_get_data("mm_get_vis_path", 3, 1)', sends: ["105,3,1"], returns: [5, 3]}
      - {call: 'mm_get_posjps("mm_get_jps", 3)', returns: [[15, 0, 100, -10, 90, 15], tool, 3]}

  - id: robot/mm_get_data/none
    description: option "none" sends nothing, returns nothing and leaves g_mm_status
    rules: [STS-007]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_data("none")', sends: [], status: unchanged, returns: []}
      - {call: 'mm_get_posjps("none")', sends: [], status: unchanged, returns: []}
      - {call: 'mm_additional_function("none")', sends: [], status: unchanged, returns: []}

  - id: robot/mm_get_data/unknown-option
    description: an unknown dispatcher option sends nothing, returns nil and sets 3097
    rules: [STS-007]
    steps:
      - {call: 'mm_get_data("mm_get_everything", 1)', sends: [], status: 3097, returns: [null]}
      - {call: 'mm_get_posjps("mm_get_all", 1)', sends: [], status: 3097, returns: [null]}
      - {call: 'mm_additional_function("mm_set_mood", 1)', sends: [], status: 3097, returns: [null]}

  - id: robot/mm_additional_function/dispatch
    description: mm_additional_function dispatches 103, 208, 207, 203 and 204 by full name
    rules: [FRM-005, STS-007, IDX-006]
    steps:
      - {call: 'mm_additional_function("mm_set_model", 1, 1)', sends: ["103,1,1"], status: 1107}
      - {call: 'mm_stop_viz()', status: 2104}
      - {call: 'mm_additional_function("mm_set_property", 1)', sends: ["208,1"], status: 2108}
      - {call: 'mm_additional_function("mm_get_property", 2)', sends: ["207,2"], returns: [50], rule: IDX-006}
      - {call: 'mm_start_viz(0)', status: 2103}
      - {call: 'mm_additional_function("mm_set_index", 3, 2)', sends: ["204,3,2"], status: 2106}
      - {call: 'mm_additional_function("mm_set_branch", 1, 1)', sends: ["203,1,1"], status: 2105}

  - id: robot/aliases/vision
    description: the short names initSocket, openSkt, startVis, getData, getPosejps and closeSkt work as the full names
    rules: [STS-007, IDX-011, IDX-006]
    robot: {connect: false}
    steps:
      - {call: 'initSocket("192.168.10.20", 50000, 2)', sends: []}
      - {call: 'openSkt()', sends: []}
      - {call: 'startVis(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}
      - {call: 'getData("mm_get_vis_data", 1)', requests: 3, status: 1100, returns: [45]}
      - {call: 'getPosejps("mm_get_pos", 45)', returns: [{len: 6}, tool, 45]}
      - {call: 'closeSkt()', sends: []}
      - {call: 'startVis(1, 0, 0)', sends: [], status: 3099, rule: STS-007}

  - id: robot/aliases/viz
    description: the short names stopViz, startViz and addFunc work as the full names
    rules: [STS-007, FRM-005]
    steps:
      - {call: 'stopViz()', sends: ["202"], status: 2104}
      - {call: 'startViz(0)', sends: ["201,0,{z6}"], status: 2103}
      - {call: 'addFunc("mm_set_index", 3, 1)', sends: ["204,3,1"], status: 2106}

  - id: robot/aliases/calibration
    description: autoCalib runs the 701 loop as mm_auto_calib
    rules: [SEQ-011, STS-007]
    feature: "701"
    steps:
      - {call: 'autoCalib(1, 0.1)', sends: ["701,0,*", "701,1,*", "701,1,*", "701,1,*"], status: 7101, rule: SEQ-011}

  # ------------------------------------------------------------------ faults and timeouts
  - id: robot/faults/error-code
    description: an injected error status (1015) is a status, not a local failure
    rules: [STS-007]
    faults: [{cmd: 101, do: error, code: 1015}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1015}
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}

  - id: robot/faults/wrong-echo
    description: a reply that echoes another command is a local failure (3099); the next command works
    rules: [STS-007]
    faults: [{cmd: 101, do: reply, text: "103,1107", local: true}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 3099}
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}

  - id: robot/faults/garbled
    description: a reply whose echo is not a number is a local failure (3099)
    rules: [STS-007]
    faults: [{cmd: 101, do: reply, text: "abc,1102", local: true}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 3099}
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}

  - id: robot/faults/short-reply
    description: a reply cut short (no terminator) times out as a local failure; the next command works
    rules: [STS-007, IDX-011, FRM-009]
    faults: [{cmd: 102, do: short, then: silence}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1"], status: 3099, returns: [0]}
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', status: 1100, returns: [45]}

  - id: robot/faults/short-reply-closed
    description: a reply cut short by a closed socket is a local failure; the library reconnects
    rules: [STS-007, IDX-011]
    faults: [{cmd: 102, do: short, then: close}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', status: 3099, returns: [0]}
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}

  - id: robot/faults/closed-socket
    description: a socket closed instead of a reply is a local failure (3099); the next command reconnects
    rules: [STS-007]
    faults: [{cmd: 202, do: close}]
    steps:
      - {call: 'mm_stop_viz()', status: 3099}
      - {call: 'mm_stop_viz()', sends: ["202"], status: 2104}

  - id: robot/timeout/silence
    description: no reply within the timeout is a local failure (3099); the next request goes on a new connection
    rules: [STS-007, FRM-009]
    faults: [{cmd: 101, do: silence}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 3099, returns: []}
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}

  - id: robot/timeout/given
    description: the timeout given to mm_init_socket (here 3 s) bounds the receive
    rules: [STS-007]
    timeout: 3
    faults: [{cmd: 202, do: silence}]
    steps:
      - {call: 'mm_stop_viz()', status: 3099, waits: [2.9, 3.5]}
      - {call: 'mm_stop_viz()', status: 2104, waits: [0, 0.5]}

  - id: robot/timeout/default-10s
    description: without a timeout argument mm_init_socket uses 10 s
    rules: [STS-007]
    robot: {connect: false}
    faults: [{cmd: 202, do: silence}]
    steps:
      - {call: 'mm_init_socket("192.168.10.20", 50000)'}
      - {call: 'mm_open_socket()'}
      - {call: 'mm_stop_viz()', status: 3099, waits: [9.9, 10.5]}

  - id: robot/timeout/slow-calls
    description: the receive timeout is measured on the controller's clock, not only by the library's own sleeps, so where every socket call takes time (controller call_time slow) a 10 s timeout still ends within 10 % of 10 s
    rules: [STS-007]
    timeout: 10
    faults: [{cmd: 202, do: silence}]
    steps:
      - {call: 'mm_stop_viz()', status: 3099, waits: [10, 11]}

  - id: robot/timeout/mid-fetch
    description: a timeout on the second batch ends the fetch with 0 and 3099 and empties the store
    rules: [IDX-011, STS-007, STS-008]
    faults: [{cmd: 102, nth: 2, do: silence}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1", "102,1"], status: 3099, returns: [0], rule: IDX-011}
      - {call: 'mm_get_pos(1)', status: 3098, returns: [null], rule: STS-008, harness: [STS-008, IDX-006]}

  - id: robot/timeout/late-reply
    description: a reply arriving after the library's timeout is never read as the answer to a newer request
    rules: [FRM-009, STS-007, IDX-011]
    faults: [{cmd: 102, do: late}]
    steps:
      - {call: 'mm_start_vision(1, 0, 0)', status: 1102}
      - {call: 'mm_get_vis_data(1)', sends: ["102,1"], status: 3099, returns: [0]}
      - {call: 'mm_start_vision(1, 0, 0)', sends: ["101,1,0,0,{z6}"], status: 1102}
      - {call: 'mm_get_vis_data(1)', status: 1100, returns: [45]}
