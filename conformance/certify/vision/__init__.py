"""Certifying a vision system build: run each case over TCP and judge its replies.

run    connect, send each case's requests, collect replies
wire   the case's connection and its wire log
judge  a case's replies against what the fixture prescribes
"""
