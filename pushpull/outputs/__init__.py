"""What a run leaves behind: its files (summary.json, trace.csv, vectors.npz), the trace read
back (`trace`), MCAP recordings, the Foxglove scene and live view, and progress lines."""
