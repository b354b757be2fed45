"""limenv: coupled LIM metro train / elevated bridge simulator."""
