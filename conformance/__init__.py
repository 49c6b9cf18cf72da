"""Everything about the conversation between robot and vision system (docs/architecture.md).

protocol/    the interface's vocabulary (pure)          vision/   the simulated vision system (pure)
check/       the rule checker (pure)                    arcs/     the simulated ARCS controller
trace/       trace format, records, MCAP files          report/   checking files, reports
net/         TCP services, server, client               capture/  recording proxy, pcap import
replay/      replay against live peers                  certify/  certification of both sides
scene_files  reading a user's scene file                data/     built-in scenes, schemas, cases
"""
