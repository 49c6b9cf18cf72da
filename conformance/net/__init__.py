"""Networking: asyncio TCP services and the blocking client.

tcp_service  ``TcpService`` (listen, number connections, fair bounded turns) and ``ServiceThread``
server       ``VisionServer``: a ``VisionSystem`` on a socket, with an optional trace
client       the blocking client tests and certification use
"""
