"""Controller synthesis: LP-PID with DOB and feedforward (FTS paper), IFF (IFF paper)."""
