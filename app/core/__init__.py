"""Cross-cutting pieces of the app: settings (and nothing domain-specific)."""
