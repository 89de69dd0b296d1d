"""``sim-vehicles fit LOG``: learn an airframe's dynamics and power from a real flight's log."""
