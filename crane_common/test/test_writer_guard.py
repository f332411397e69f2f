"""WriterGuard: a command topic is refused while an untrusted writer is on it, and the log
tells an intruder (an error naming it) from a writer discovery has not named yet (info)."""

from __future__ import annotations

from types import SimpleNamespace

from crane_common.ros import UNNAMED_NODE, WriterGuard

TOPIC = "/crane/joystick"
PLAYER = ("/crane", "scenario_player")
NOT_YET_NAMED = ("_NODE_NAMESPACE_UNKNOWN_", UNNAMED_NODE)  # as rmw reports it meanwhile


class Log:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def error(self, text: str) -> None:
        self.lines.append(("error", text))

    def info(self, text: str) -> None:
        self.lines.append(("info", text))


class Graph:
    """The slice of a Node and a Subscription that WriterGuard reads."""

    def __init__(self) -> None:
        self.writers: list[tuple[str, str]] = []
        self.log = Log()
        self.topic_name = TOPIC

    def get_logger(self) -> Log:
        return self.log

    def resolve_topic_name(self, topic: str) -> str:
        return topic

    def get_publishers_info_by_topic(self, topic: str) -> list[SimpleNamespace]:
        assert topic == TOPIC
        return [SimpleNamespace(node_namespace=ns, node_name=n) for ns, n in self.writers]

    def get_publisher_count(self) -> int:
        return len(self.writers)


def guard(graph: Graph) -> WriterGuard:
    return WriterGuard(graph, graph, frozenset({"/crane/scenario_player"}), max_writers=1)  # type: ignore[arg-type]


def test_a_writer_not_yet_named_is_refused_without_an_error_then_accepted():
    graph = Graph()
    g = guard(graph)
    graph.writers = [NOT_YET_NAMED]
    assert not g.accepts()
    assert g.refused == 1
    assert graph.log.lines == [
        ("info", f"refusing {TOPIC} until the graph names its new writer (1 not yet named)")
    ]
    graph.writers = [PLAYER]  # discovery names it: the trusted player
    g.refresh()
    assert g.accepts()
    assert g.refused == 1
    assert graph.log.lines[1:] == [("info", f"accepting {TOPIC} again: every writer is trusted")]


def test_an_intruder_is_refused_and_named_in_an_error():
    graph = Graph()
    g = guard(graph)
    graph.writers = [PLAYER]
    assert g.accepts()
    graph.writers = [PLAYER, ("/crane", "intruder")]
    assert not g.accepts()
    assert not g.accepts()
    assert g.refused == 2
    [(level, text)] = graph.log.lines  # said once, not with every refused message
    assert level == "error"
    assert text.startswith(f"refusing {TOPIC}: published by /crane/intruder, not by ")
    assert g.report() == f"{TOPIC}: /crane/intruder"


def test_an_intruder_beside_an_unnamed_writer_is_still_an_error():
    graph = Graph()
    g = guard(graph)
    graph.writers = [NOT_YET_NAMED, ("/", "intruder")]
    assert not g.accepts()
    [(level, text)] = graph.log.lines
    assert level == "error"
    assert "published by /intruder," in text
