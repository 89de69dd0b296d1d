"""What both ends of the wire speak: dialect, frame codec, signing, .tlog files, URLs, and the
datagram adapter. It imports neither the simulator nor the twin, so either side can load it
without loading the other (this ``__init__`` loads nothing)."""
