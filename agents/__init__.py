"""Controllers with one batched interface (PID, LQR, SB3 policies)."""
