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
        self.reads = 0  # graph reads (the costly call)

    def get_logger(self) -> Log:
        return self.log

    def resolve_topic_name(self, topic: str) -> str:
        return topic

    def get_publishers_info_by_topic(self, topic: str) -> list[SimpleNamespace]:
        assert topic == TOPIC
        self.reads += 1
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


def test_the_timers_watch_reads_the_graph_only_when_it_may_have_changed():
    """A graph read costs the node's thread about 0.3 ms; the drive's watch runs at 20 Hz."""
    graph = Graph()
    g = guard(graph)
    graph.writers = [PLAYER]
    assert g.watch(0.0) == [] and graph.reads == 1  # the first watch reads
    for now in (0.05, 0.1, 0.5, 0.95):
        assert g.watch(now) == []
    assert graph.reads == 1  # nothing changed: no read
    graph.writers = [PLAYER, ("/crane", "intruder")]  # DDS counts a new writer
    assert g.watch(0.96) == ["/crane/intruder"] and graph.reads == 2
    assert g.watch(1.0) == ["/crane/intruder"] and graph.reads == 2
    assert g.watch(1.96) == ["/crane/intruder"] and graph.reads == 3  # every_s (1 s) passed


def test_the_watch_keeps_reading_while_a_writer_is_not_named_yet():
    graph = Graph()
    g = guard(graph)
    graph.writers = [NOT_YET_NAMED]
    g.watch(0.0)
    g.watch(0.05)
    assert graph.reads == 2  # the same count, but the graph has a name to give
    graph.writers = [PLAYER]  # named now (the count is the same): the trusted player
    assert g.watch(0.1) == [] and graph.reads == 3
    assert g.accepts()
    g.watch(0.15)
    assert graph.reads == 3
