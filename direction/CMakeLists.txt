# Header-only event types (std only): what motion links.
argonaut_module(direction_events HEADER_ONLY)
