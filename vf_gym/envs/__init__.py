"""Gymnasium environments (registered on import of vf_gym)."""
