"""Who writes a topic: one writer per command or state topic, named, as ros2_control lets one
controller claim a command interface.

DDS here gives a message no sender identity (rclpy's MessageInfo carries timestamps and
sequence numbers only, and the PyPI Fast DDS has no security plugins), so a node that must
take a topic from one writer watches the topic's publishers by graph introspection
(Node.get_publishers_info_by_topic) and treats a second writer, or one that is not the
configured node, as a fault for as long as it lasts. `writer_conflict` is the rule (no rclpy);
WriterWatch applies it to a node's topics.
"""
from __future__ import annotations

import dataclasses

ANY = "any"     # a rule's source: any one writer (a teleop tool); documented as unsafe


def qualified(name: str) -> str:
    """A node name as /namespace/name ('lvs_controller' -> '/lvs_controller')."""
    return name if name.startswith("/") else "/" + name


def writer_conflict(topic: str, writers, source: str | None, single: bool = True) -> str:
    """Why the writers (fully qualified node names, one per publisher) of `topic` are a fault,
    "" if they are not: a writer other than `source` (None: any node may write), or with
    `single` more than one writer (two nodes of the same name count twice: a second
    lvs_controller, a second hoap1_bridge)."""
    writers = list(writers)
    if source is not None:
        for w in writers:
            if w != source:
                return f"writer {w} on {topic} is not its source {source}"
    if single and len(writers) > 1:
        return f"second writer {writers[1]} on {topic} (writers: {', '.join(writers)})"
    return ""


@dataclasses.dataclass(frozen=True)
class Rule:
    topic: str
    source: str | None      # fully qualified node name; None: any node
    single: bool = True     # at most one writer


class WriterWatch:
    """The writer rules of one node. check() asks the graph (about 0.1 ms a topic) and returns
    the first conflict's reason, "" if none; `reason` keeps the last one."""

    def __init__(self, node, rules):
        self.node = node
        self.rules = [Rule(node.resolve_topic_name(r.topic), r.source, r.single) for r in rules]
        self.reason = ""

    def writers(self, topic: str) -> list[str]:
        out = []
        for info in self.node.get_publishers_info_by_topic(topic):
            ns = info.node_namespace.rstrip("/")
            out.append(f"{ns}/{info.node_name}")
        return out

    def check(self) -> str:
        self.reason = ""
        for rule in self.rules:
            self.reason = writer_conflict(rule.topic, self.writers(rule.topic), rule.source, rule.single)
            if self.reason:
                break
        return self.reason
