"""The robot across a process boundary: the twin as a wall-clock robot server, the controller in a
real-time loop, the protocol between them (docs/protocol.md)."""
