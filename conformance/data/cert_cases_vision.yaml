# Vision-side certification cases (spec/certification.md): arcsmm plays the robot against a vision
# system set up with the certification fixture. This file is data: cert_catalog.py loads it, expands
# `matrix` variants and the generated field-error variants, and hashes the canonical form into
# `catalogue_version`. Change a case's meaning => give it a new ID (IDs are stable).
#
# A step is one of
#   send: TEXT            one request (\r appended)
#   fetch: TEXT           the same request repeated while all-sent = 0 (at most 50 / 1,000 replies)
#   raw: TEXT             bytes exactly as written (YAML escapes: \r, \n); `pad: N` repeats the last
#                         character until the text is N bytes long (an oversized line)
# with optional
#   status: CODE | [CODE, ...] | none   the acceptable status(es) of every reply (none: 601, no status)
#   new_conn: true        close the connection and open a new one before this step
#   quiet: S              after the replies, listen S seconds (at most --timeout) for unsolicited bytes
# What the fixture prescribes beyond the status (counts, flags, labels, positions, lists, values,
# states) is compared with the reference model of the fixture, which sees the same requests.
# Placeholders: {z6} six zeros, {pose6} a plausible flange pose, {joints6} plausible joints, {current}
# the 101 type-1 pose of the profile (joints + flange, 12 values; joints only, 6, in 1.6), {block} ",1" where 106/206 carry blockNum (>= 2.1), else "".
version: "1.0"

# One valid request per command (and what it needs first), for the generated field-error cases
# vision/<cmd>/fields/{too-few,too-many,not-a-number}: each must be answered <cmd>,3002.
requests:
  101: "101,1,0,0,{z6}"
  102: "102,1"
  103: "103,1,1"
  105: "105,3,1"
  106: "106,3{block}"
  110: "110,1"
  111: "111,3,1"
  501: "501,1,300,200,150"
  201: "201,0,{z6}"
  202: "202"
  203: "203,1,1"
  204: "204,3,1"
  205: "205,1"
  206: "206{block}"
  207: "207,2"
  208: "208,1"
  210: "210,1"
  701: "701,0,{pose6},{z6}"
  901: "901"

cases:
  # ------------------------------------------------------------------ Mech-Vision: 101 / 102
  - id: vision/101/start
    description: 101 on project 1 with pose type 0 answers 101,1102
    rules: [STS-001, FRM-004, FRM-006]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}

  - id: vision/101/pose-type-1
    description: 101 with pose type 1 (current joints and flange pose) is accepted
    rules: [STS-001, STS-004]
    steps:
      - {send: "101,1,0,1,{current}", status: 1102}

  - id: vision/101/pose-type-2
    description: 101 with pose type 2 (flange pose) is accepted
    rules: [STS-001, STS-004]
    steps:
      - {send: "101,1,0,2,{pose6}", status: 1102}

  - id: vision/101/pose-type-3
    description: 101 with pose type 3 (predefined joints) is accepted (profiles >= 1.7)
    rules: [STS-001, STS-004]
    profiles: ["1.8", "2.1", "2.2"]
    steps:
      - {send: "101,1,0,3,10,20,30,40,50,60", status: 1102}

  - id: vision/101/bad-pose-type
    description: 101 with pose type 4 answers 1026
    rules: [STS-004, STS-003]
    steps:
      - {send: "101,1,0,4,{z6}", status: 1026}

  - id: vision/101/negative-expected-count
    description: 101 with expectedCount -1 answers 1005
    rules: [STS-004]
    steps:
      - {send: "101,1,-1,0,{z6}", status: 1005}

  - id: vision/102/batches
    description: 45 vision points arrive as 20 + 20 + 5 with all-sent 0, 0, 1, labels 1..45 in order
    rules: [IDX-001, IDX-003, VAL-001, VAL-005, FRM-006, STS-001]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}

  - id: vision/102/expected-count-10
    description: with expectedCount 10 one batch of 10 arrives, all-sent 1
    rules: [IDX-002, IDX-003, VAL-005]
    steps:
      - {send: "101,1,10,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}

  - id: vision/102/expected-count-25
    description: with expectedCount 25 the points arrive as 20 + 5
    rules: [IDX-002, IDX-003, IDX-001, VAL-005]
    steps:
      - {send: "101,1,25,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}

  - id: vision/102/expected-count-above-total
    description: with expectedCount 100 all 45 points arrive (the min of N and what the run produced)
    rules: [IDX-002, IDX-003, VAL-005]
    steps:
      - {send: "101,1,100,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}

  - id: vision/102/after-last-batch
    description: a 102 after the all-sent-1 batch answers the no-result code 1002, not a batch
    rules: [IDX-003, STS-004]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}
      - {send: "102,1", status: 1002}

  - id: vision/102/new-start-discards
    description: a new 101 discards undelivered points; the next fetch starts again at label 1
    rules: [IDX-003, VAL-005]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {send: "102,1", status: 1100}
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {fetch: "102,1", status: 1100}

  - id: vision/102/no-result
    description: project 2 yields no points; its 102 answers 1002
    rules: [STS-004]
    steps:
      - {send: "101,2,0,0,{z6}", status: 1102}
      - {send: "102,2", status: 1002}

  - id: vision/102/wrong-output-port
    description: 102 on the path-planning project 3 answers 1016
    rules: [STS-004]
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {send: "102,3", status: 1016}

  - id: vision/110/custom-data
    description: 110 delivers the 45 points one per reply, each with 7 custom elements
    rules: [IDX-003, IDX-010, VAL-001, VAL-005, FRM-006]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {fetch: "110,1", status: 1100}

  - id: vision/110/expected-count-3
    description: 110 with expectedCount 3 delivers 3 points, the last with all-sent 1
    rules: [IDX-002, IDX-003, VAL-005]
    steps:
      - {send: "101,1,3,0,{z6}", status: 1102}
      - {fetch: "110,1", status: 1100}

  - id: vision/110/wrong-output-port
    description: 110 on the path-planning project 3 answers 1016
    rules: [STS-004]
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {send: "110,3", status: 1016}

  # ------------------------------------------------------------------ Mech-Vision: 103 / 501
  - id: vision/103/switch-recipe
    description: 103 switches project 1 to recipe 2 and back to 1
    rules: [STS-001]
    steps:
      - {send: "103,1,2", status: 1107}
      - {send: "103,1,1", status: 1107}

  - id: vision/501/set-dimensions
    description: 501 sets object dimensions on project 1 (Read Object Dimensions step)
    rules: [STS-001]
    feature: "501"
    steps:
      - {send: "501,1,300,200,150", status: 1108}

  - id: vision/501/invalid-dimensions
    description: 501 with a zero length answers 1022
    rules: [STS-004]
    feature: "501"
    steps:
      - {send: "501,1,0,200,150", status: 1022}

  - id: vision/501/no-dimensions-step
    description: 501 on projects 2 and 3 (no Read Object Dimensions step) answers 1021
    rules: [STS-004]
    feature: "501"
    steps:
      - {send: "501,2,300,200,150", status: 1021}
      - {send: "501,3,300,200,150", status: 1021}

  # ------------------------------------------------------------------ Mech-Vision: 105 / 106 / 111
  - id: vision/105/path-{pose}
    description: "105 with wpPoseType {type} delivers project 3's 5 waypoints in one batch, Vision Move position 3"
    matrix:
      - {pose: joints, type: 1}
      - {pose: tcp, type: 2}
    rules: [IDX-001, IDX-003, IDX-004, VAL-001, VAL-005, STS-001]
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {fetch: "105,3,{type}", status: 1103}

  - id: vision/105/after-last-batch
    description: a 105 after the all-sent-1 batch answers 1002
    rules: [IDX-003, STS-004]
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {fetch: "105,3,1", status: 1103}
      - {send: "105,3,1", status: 1002}

  - id: vision/105/wrong-output-port
    description: 105 on project 1 (no path planning) answers 1016
    rules: [STS-004]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {send: "105,1,1", status: 1016}

  - id: vision/105/bad-pose-type
    description: 105 with wpPoseType 3 answers 1026
    rules: [STS-004]
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {send: "105,3,3", status: 1026}

  - id: vision/106/do-list
    description: after a completed 105 fetch, 106 answers project 3's DO list 1, 3, 5, 6 then -1 (64 entries)
    rules: [IDX-007, VAL-005, STS-001]
    feature: "106"
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {fetch: "105,3,1", status: 1103}
      - {send: "106,3{block}", status: 1106}

  - id: vision/106/after-plan-fetch
    description: after a completed 111 fetch, 106 answers the DO list
    rules: [IDX-007, VAL-005]
    feature: "106"
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {fetch: "111,3,1", status: 1103}
      - {send: "106,3{block}", status: 1106}

  - id: vision/106/before-path-fetch
    description: 106 right after 101 (no completed path fetch) answers 1008
    rules: [STS-004]
    feature: "106"
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {send: "106,3{block}", status: 1008}

  - id: vision/106/no-path-project
    description: 106 on project 1 (no path planning) answers 1008
    rules: [STS-004]
    feature: "106"
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {send: "106,1{block}", status: 1008}

  - id: vision/111/plan-{pose}
    description: "111 with wpPoseType {type} delivers 5 waypoints one per reply; the 3rd is the Vision Move with 21 plan values and 2 custom elements"
    matrix:
      - {pose: joints, type: 1}
      - {pose: tcp, type: 2}
    rules: [IDX-003, IDX-008, IDX-010, VAL-001, VAL-005, FRM-006, STS-001]
    feature: "111"
    steps:
      - {send: "101,3,0,0,{z6}", status: 1102}
      - {fetch: "111,3,{type}", status: 1103}

  - id: vision/111/wrong-output-port
    description: 111 on project 1 (no path planning) answers 1016
    rules: [STS-004]
    feature: "111"
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {send: "111,1,1", status: 1016}

  # ------------------------------------------------------------------ Mech-Vision: errors
  - id: vision/errors/unknown-project
    description: 101, 102, 103 and 105 for projects 4 and 99 (not in the fixture) answer 1011
    rules: [STS-004, STS-002]
    steps:
      - {send: "101,4,0,0,{z6}", status: 1011}
      - {send: "101,99,0,0,{z6}", status: 1011}
      - {send: "102,4", status: 1011}
      - {send: "103,4,1", status: 1011}
      - {send: "105,99,1", status: 1011}

  - id: vision/errors/unknown-recipe
    description: 103 to recipe 3 of project 1 (recipes 1 and 2) answers 1012
    rules: [STS-004]
    steps:
      - {send: "103,1,3", status: 1012}

  - id: vision/errors/recipes-not-configured
    description: 103 on projects 2 and 3 (no recipes) answers 1013
    rules: [STS-004]
    steps:
      - {send: "103,2,1", status: 1013}
      - {send: "103,3,1", status: 1013}

  - id: vision/errors/fetch-before-start
    description: a fetch for project 2 without a run to deliver answers a no-result code (1020 never started, 1002 started before)
    rules: [STS-004]
    steps:
      - {send: "102,2", status: [1020, 1002]}
      - {send: "110,2", status: [1020, 1002]}

  - id: vision/errors/unknown-command
    description: an unknown command code answers <cmd>,3001
    rules: [STS-004, FRM-004]
    steps:
      - {send: "999", status: 3001}
      - {send: "555,1,2", status: 3001}

  - id: vision/errors/malformed-field
    description: a field that is not a number answers <cmd>,3002; a non-integer first field is echoed as 0
    rules: [STS-004, FRM-004]
    steps:
      - {send: "101,abc,0,0,{z6}", status: 3002}
      - {send: "102,1.5", status: 3002}
      - {send: "abc", status: 3002}

  # ------------------------------------------------------------------ Mech-Viz (every case starts with 202)
  - id: vision/201/start-{pose}
    description: "201 with pose type {type} answers 201,2103"
    matrix:
      - {pose: home, type: 0, values: "{z6}"}
      - {pose: current, type: 1, values: "{joints6},{pose6}"}
      - {pose: predefined, type: 2, values: "10,20,30,40,50,60"}
    rules: [STS-001, STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,{type},{values}", status: 2103}

  - id: vision/201/bad-pose-type
    description: 201 with pose type 3 answers 2012
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,3,{z6}", status: 2012}

  - id: vision/201/restart-while-running
    description: 201 while Mech-Viz runs restarts the run; the fetch starts again with 20 + 5
    rules: [STS-004, IDX-003, VAL-005]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "205,1", status: 2100}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "205,1", status: 2100}

  - id: vision/202/stop
    description: 202 stops a running Mech-Viz project
    rules: [STS-001]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "202", status: 2104}

  - id: vision/202/stop-while-idle
    description: 202 while Mech-Viz is idle answers 2104
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "202", status: 2104}

  - id: vision/203/set-branch
    description: 203 on branch step 1 with exits 1 and 2 answers 2105
    rules: [STS-001]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "203,1,1", status: 2105}
      - {send: "203,1,2", status: 2105}

  - id: vision/203/bad-branch-step
    description: 203 on branch step 9 (not in the fixture) answers 2024
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "203,9,1", status: 2024}

  - id: vision/203/bad-exit
    description: 203 with exit 3 on branch step 1 (exits 1-2) answers 2018
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "203,1,3", status: 2018}

  - id: vision/204/set-index
    description: 204 on index step 3 with indexes 1 and 10 answers 2106
    rules: [STS-001]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "204,3,1", status: 2106}
      - {send: "204,3,10", status: 2106}

  - id: vision/204/bad-index-step
    description: 204 on index step 9 (not in the fixture) answers 2026
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "204,9,1", status: 2026}

  - id: vision/204/bad-index
    description: 204 with index 11 on index step 3 (indexes 1-10) answers 2027
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "204,3,11", status: 2027}

  - id: vision/205/path-{pose}
    description: "205 with wpPoseType {type} delivers 25 waypoints as 20 + 5; Vision Move position 3, then 0"
    matrix:
      - {pose: joints, type: 1}
      - {pose: tcp, type: 2}
    rules: [IDX-001, IDX-003, IDX-004, VAL-001, VAL-005, FRM-006, STS-001]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "205,{type}", status: 2100}

  - id: vision/205/after-branch-and-index
    description: 204 then 203 then the fetch (a Viz fetch does not wait for 203)
    rules: [STS-004, IDX-003, VAL-005]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "204,3,2", status: 2106}
      - {send: "203,1,2", status: 2105}
      - {fetch: "205,1", status: 2100}

  - id: vision/205/after-last-batch
    description: a 205 after the all-sent-1 batch answers 2022
    rules: [IDX-003, STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "205,1", status: 2100}
      - {send: "205,1", status: 2022}

  - id: vision/205/bad-pose-type
    description: 205 with wpPoseType 3 answers 2012
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "205,3", status: 2012}

  - id: vision/206/do-list
    description: after a completed 205 fetch, 206 answers the DO list 2, 4 then -1 (64 entries)
    rules: [IDX-007, VAL-005, STS-001]
    feature: "206"
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "205,1", status: 2100}
      - {send: "206{block}", status: 2102}

  - id: vision/206/after-stop
    description: 206 still answers the last completed fetch's DO list after 202
    rules: [IDX-007, VAL-005]
    feature: "206"
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "205,1", status: 2100}
      - {send: "202", status: 2104}
      - {send: "206{block}", status: 2102}

  - id: vision/206/before-fetch
    description: 206 after a 201 without a completed Viz fetch answers 2011
    rules: [STS-004]
    feature: "206"
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "206{block}", status: 2011}

  - id: vision/210/format-{format}
    description: "210 format {format} delivers 25 waypoints one per reply; the 3rd is the Vision Move with 2 custom elements{plan}"
    matrix:
      - {format: 1, plan: ""}
      - {format: 2, plan: ""}
      - {format: 3, plan: " and 21 plan values"}
      - {format: 4, plan: " and 21 plan values"}
    rules: [IDX-003, IDX-008, IDX-010, VAL-001, VAL-005, FRM-006, STS-001]
    feature: "210"
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {fetch: "210,{format}", status: 2100}

  - id: vision/210/bad-format
    description: 210 with format 5 answers 2012
    rules: [STS-004]
    feature: "210"
    steps:
      - {send: "202", status: 2104}
      - {send: "201,0,{z6}", status: 2103}
      - {send: "210,5", status: 2012}

  - id: vision/errors/viz-idle
    description: 203, 204 and 205 while Mech-Viz is idle answer 2019, 2028 and 2022
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "203,1,1", status: 2019}
      - {send: "204,3,1", status: 2028}
      - {send: "205,1", status: 2022}

  - id: vision/errors/viz-idle-210
    description: 210 while Mech-Viz is idle answers 2022
    rules: [STS-004]
    feature: "210"
    steps:
      - {send: "202", status: 2104}
      - {send: "210,1", status: 2022}

  # ------------------------------------------------------------------ property_config
  - id: vision/207/read-property
    description: 207 on read ID 2 answers 207,2109,50 (the value written in property_config)
    rules: [STS-001, VAL-005]
    steps:
      - {send: "202", status: 2104}
      - {send: "207,2", status: 2109}

  - id: vision/208/set-property
    description: 208 on write ID 1 answers 2108; 207 on ID 2 then answers 50
    rules: [STS-001, VAL-005]
    steps:
      - {send: "202", status: 2104}
      - {send: "208,1", status: 2108}
      - {send: "207,2", status: 2109}

  - id: vision/errors/unknown-config
    description: 207 / 208 on config 9, 207 on write ID 1 and 208 on read ID 2 answer 3008
    rules: [STS-004]
    steps:
      - {send: "202", status: 2104}
      - {send: "207,9", status: 3008}
      - {send: "208,9", status: 3008}
      - {send: "207,1", status: 3008}
      - {send: "208,2", status: 3008}

  # ------------------------------------------------------------------ notify, calibration, status
  - id: vision/601/notify
    description: 601 right after 101 on project 1 answers 601,1001 (no status field); a second 601 answers 601,0
    rules: [VAL-005, FRM-006]
    feature: "601"
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102}
      - {send: "601", status: none}
      - {send: "601", status: none}

  - id: vision/601/none-pending
    description: 601 after a run of project 2 (no Notify step) answers 601,0; extra fields are ignored
    rules: [VAL-005]
    feature: "601"
    steps:
      - {send: "101,2,0,0,{z6}", status: 1102}
      - {send: "601,1,2", status: none}

  # Was vision/701/loop, which expected calibState 1 with zeros: a new ID for the new expectation.
  - id: vision/701/loop-last-pose
    description: "701,0 hands out 3 calibration points (calibState 0), then answers calibState 1 with the flange pose and joints of the robot's last 701 request (not zeros)"
    rules: [STS-001, VAL-001, VAL-005]
    feature: "701"
    steps:
      - {send: "701,0,{pose6},{z6}", status: 7101}
      - {send: "701,1,{pose6},{joints6}", status: 7101}
      - {send: "701,1,{pose6},{joints6}", status: 7101}
      - {send: "701,1,{pose6},{joints6}", status: 7101}

  - id: vision/701/restart
    description: "701,0 in the middle of a loop restarts it at the first point"
    rules: [STS-004, VAL-005]
    feature: "701"
    steps:
      - {send: "701,0,{pose6},{z6}", status: 7101}
      - {send: "701,1,{pose6},{z6}", status: 7101}
      - {send: "701,0,{pose6},{z6}", status: 7101}
      - {send: "701,1,{pose6},{z6}", status: 7101}
      - {send: "701,1,{pose6},{z6}", status: 7101}
      - {send: "701,1,{pose6},{z6}", status: 7101}

  - id: vision/701/failed-to-reach
    description: "701,2 (robot failed to reach the point) answers 7004"
    rules: [STS-004]
    feature: "701"
    steps:
      - {send: "701,0,{pose6},{z6}", status: 7101}
      - {send: "701,2,{pose6},{z6}", status: 7004}

  - id: vision/901/status
    description: "901 answers 901,1101 (<= 1.8) or 901,9100,1,1,1 (>= 2.1: Mech-Vision, Mech-Viz open, cameras connected)"
    rules: [STS-001, VAL-005, FRM-006]
    steps:
      - {send: "901", status: [1101, 9100]}

  # ------------------------------------------------------------------ framing
  - id: vision/framing/terminator-and-echo
    description: every reply ends with exactly one \r and echoes its request's command code
    rules: [FRM-001, FRM-004, FRM-002]
    steps:
      - {send: "901", status: [1101, 9100]}
      - {send: "202", status: 2104}
      - {send: "103,1,1", status: 1107}

  - id: vision/framing/no-unsolicited
    description: one response per request and nothing more (a short listen after the reply)
    rules: [FRM-003]
    steps:
      - {send: "901", status: [1101, 9100], quiet: 0.3}

  - id: vision/framing/pipelined
    description: three requests in one write are answered in request order on the same connection
    rules: [FRM-003, FRM-004]
    steps:
      - {raw: "202\r901\r103,1,2\r", status: [2104, 1101, 9100, 1107]}

  - id: vision/framing/per-command-connections
    description: one connection per command; cycle state is shared across connections (20 + 20 + 5)
    rules: [FRM-003, IDX-003, VAL-005]
    steps:
      - {send: "101,1,0,0,{z6}", status: 1102, new_conn: true}
      - {send: "102,1", status: 1100, new_conn: true}
      - {send: "102,1", status: 1100, new_conn: true}
      - {send: "102,1", status: 1100, new_conn: true}
      - {send: "202", status: 2104, new_conn: true}
      - {send: "201,0,{z6}", status: 2103, new_conn: true}
      - {send: "205,1", status: 2100, new_conn: true}

  - id: vision/framing/crlf
    description: a \n right after \r is ignored (one reply per request)
    rules: [FRM-003]
    steps:
      - {raw: "901\r\n", status: [1101, 9100]}
      - {raw: "202\r\n", status: 2104}

  - id: vision/framing/empty-frame
    description: an empty frame is ignored
    rules: [FRM-003]
    steps:
      - {raw: "\r901\r", status: [1101, 9100]}

  - id: vision/framing/tolerant-fields
    description: spaces around fields, a leading + and -0 are accepted
    rules: [STS-004]
    steps:
      - {send: "103, 1, 2", status: 1107}
      - {send: "101,+1,0,0,-0,0.0,0,0,0,0", status: 1102}

  - id: vision/framing/oversized-line
    description: a request line over 4096 bytes is answered <cmd>,3002 (then the server closes)
    rules: [STS-004, FRM-004]
    steps:
      - {raw: "901,1", pad: 5000, status: 3002}
