"""ShipLab web layer: thin adapters (JSON API, pages, LTI) over :mod:`simcore`."""
