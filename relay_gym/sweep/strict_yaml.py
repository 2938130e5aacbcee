"""A YAML loader for grid files that refuses a key written twice in one mapping."""

from __future__ import annotations

import yaml


class DuplicateKey(yaml.YAMLError):
    """A key written twice in one mapping of a grid file."""


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key written twice in one mapping."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                twice = key in seen
            except TypeError:  # an unhashable key: PyYAML's own error says so below
                break
            if twice:
                line = key_node.start_mark.line + 1
                raise DuplicateKey(f"line {line}: key {key!r} appears twice in one mapping; "
                                    "keep one (YAML would silently use the last)")  # fmt: skip
            seen.add(key)
        return super().construct_mapping(node, deep=deep)
