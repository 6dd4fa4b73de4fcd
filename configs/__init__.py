"""The default configs, shipped as package data of ``tvc_gym.configs`` (YAML files only)."""
