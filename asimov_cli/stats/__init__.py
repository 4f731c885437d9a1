"""Link statistics over a window of telemetry (`asimov stats`): model and wire only, no UI."""
