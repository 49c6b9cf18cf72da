"""The simulated AUBO ARCS controller: exactly the API of docs/spec/arcs-api.md, nothing more.

api          the ARCS API catalogue (templates/arcs_lua/arcs_api.json) and the mm_* names
bindings     argument types of each simulated function, checked as a binding does
kinematics   the toy arm (forward / inverse kinematics)
lua_boot     the standard library, ``require('aubo')`` and the robot environment
lua_sandbox  the program's plain globals, built from an allow-list and sealed from the host
lua_patterns string patterns inside the budgets (a Lua copy of Lua's matcher for costly calls)
lua_compile  the Lua 5.3 compile check shared by lint and certification
motion       the motion queue (getQueueSize, isSteady, sched.sync)
sockets      socketOpen / socketSendLine / socketReadString and the named variables
runtime      ``ArcsRuntime``: runs a program under budgets on a clock
script_protocol  AUBO's script protocol (port 30002) and the script shape of its guide
trace        the program events a run writes (/arcs/event)
variants     the readings of what AUBO's documents leave open (docs/arcs-runtime.md)
"""
