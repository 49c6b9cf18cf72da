"""Capturing real traffic: the recording proxy and pcap / pcapng import.

proxy           the transparent recorder between robot and vision system
pcap_file       pcap and pcapng files -> packets
packets         link, IP and TCP headers -> segments
tcp_reassembly  segments -> ordered byte streams per connection
pcap_import     a capture -> a trace
"""
