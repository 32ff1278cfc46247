"""Vehicle presets as TOML data files."""
