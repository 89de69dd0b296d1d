"""The truth, as its own layer: the world behind the wire measured in-process, the world's
bound and baselines, random headings' floor. Only the in-process stand-in for the physical
vehicles (``mavtwin.envs``), evaluation and experiments may import it; the agent never
does (it is judged through ``envs.physical_space``, which gives it scores, not the world)."""
