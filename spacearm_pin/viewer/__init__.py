"""Browser inspection: a headless meshcat server on loopback, animations, static HTML."""
