"""python -m fwmav_swarm.pollination.scenario  -> the key table of docs/scenarios.md"""
from .docs import schema_markdown

print(schema_markdown())
