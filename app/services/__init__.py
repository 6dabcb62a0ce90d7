"""Use cases shared by the JSON API, the HTML pages and LTI (no HTTP types in here)."""
