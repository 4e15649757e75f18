"""Which String topic of some recordings holds the activity labels, and the classes it names
(for `proprio_logs.ingest.profile_draft`).

A label is a class: every distinct value over all the recordings, in order of first appearance,
whether it changes every few seconds or is one message per run (a terrain, a session's task),
except the values that say there is no label (`no_label`: ``unlabelled``, ``unknown``, ``none``,
``null``, empty, ``-``): those stretches stay not annotated (not trained on, not scored, never a
deviation: `proprio_logs.fusion.labels.is_class`), as an annotator who left a gap meant, instead
of a class of everything between the activities that a model would be taught to predict.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from proprio_logs.errors import ProfileError, TopicError
from proprio_logs.ingest.recording import read_labels
from proprio_logs.ingest.summary import label_durations
from proprio_logs.types import Annotations, RecordingMeta

MAX_CLASSES = 50
"""Most distinct values a topic may hold to be taken for activity labels (a chatter topic of
free text holds a new one in every message)."""

STANDARD_TOPIC = "/activity/commanded"
HINTS = ("activity", "command", "label", "annotation", "behaviour", "behavior", "phase", "task", "terrain")
"""Words of a topic name that say it holds labels (any such topic is taken first)."""


NO_LABEL = frozenset({"", "-", "--", "unlabelled", "unlabeled", "unknown", "none", "null", "n/a", "nan"})
"""Values (case and surrounding blanks aside) that mark a stretch as not annotated."""


def no_label(value: str | None) -> bool:
    """True for a value that says "no label" (`NO_LABEL`), and for None."""
    return value is None or value.strip().lower() in NO_LABEL


def is_string(msgtype: str) -> bool:
    """``std_msgs/String`` in any spelling (``std_msgs/msg/String``, a JSON schema named so)."""
    return msgtype.replace(".", "/").split("/")[-1] == "String"


@dataclass(frozen=True)
class AnnotationChoice:
    """The annotation topic, its classes (first appearance order) with seconds each, and why
    every String topic was or was not taken (topic -> sentence)."""

    topic: str
    classes: tuple[str, ...]
    seconds: dict[str, float]
    reasons: dict[str, str]
    missing: tuple[Path, ...]
    """Recordings without the annotation topic (their steps are not annotated)."""


def _label_like(per_file: Sequence[Annotations], hinted: bool) -> str | None:
    """None if the values read look like activity labels, else why not."""
    values = [lab for a in per_file for lab in a.labels if not no_label(lab)]
    distinct = list(dict.fromkeys(values))
    if not distinct:
        return "it holds no value but ones that say there is no label"
    if len(distinct) > MAX_CLASSES:
        return f"{len(distinct)} distinct values (such as {distinct[0]!r}): free text, not activity labels"
    if hinted:
        return None
    repeats = any(len(set(a.labels)) < len(a.labels) for a in per_file)
    if repeats or all(len(a) <= 1 for a in per_file):
        return None
    return f"every message a new value (such as {distinct[0]!r}): free text, not activity labels"


def choose_annotation(
    paths: Sequence[Path],
    metas: Mapping[Path, RecordingMeta],
    exclude: Mapping[str, str],
    given: str | None = None,
) -> AnnotationChoice:
    """The annotation of ``paths``: ``given``, else `STANDARD_TOPIC`, else a String topic named
    with one of `HINTS`, else any String topic whose values look like labels (values repeat, or
    one message per recording), each with at most `MAX_CLASSES` values. `ProfileError` (``param``
    ``annotation``) when none is, naming the String topics and how to add a label topic, and
    when the labels name fewer than two classes."""
    strings = sorted(
        {t for m in metas.values() for t, i in m.topics.items() if is_string(i.type) and i.count and t not in exclude}
    )
    if given is not None and not any(given in m.topics for m in metas.values()):
        every = sorted({t for m in metas.values() for t in m.topics})
        raise TopicError(
            f"annotation topic {given} is in none of the recordings; their topics are {every}.", param="annotation"
        )
    order = [given] if given is not None else []
    order += [t for t in strings if t == STANDARD_TOPIC]
    order += [t for t in strings if t not in order and any(h in t.lower() for h in HINTS)]
    order += [t for t in strings if t not in order]
    reasons: dict[str, str] = {}
    for topic in order:
        having = [p for p in paths if topic in metas[p].topics]
        per_file = [read_labels(p, topic) for p in having]
        why = _label_like(per_file, hinted=topic == given or any(h in topic.lower() for h in HINTS))
        if why is not None:
            reasons[topic] = f"not the annotation: {why}"
            continue
        classes = tuple(dict.fromkeys(lab for a in per_file for lab in a.labels if not no_label(lab)))
        seconds: dict[str, float] = {}
        for p, a in zip(having, per_file):
            for lab, s in label_durations(a, metas[p].end_ns).items():
                seconds[lab] = seconds.get(lab, 0.0) + s
        unlabelled = {lab: s for lab, s in seconds.items() if no_label(lab) and lab}
        seconds = {lab: s for lab, s in seconds.items() if not no_label(lab)}
        if len(classes) < 2:
            given_n = f"the {len(paths)} recordings" if len(paths) > 1 else "the recording"
            raise ProfileError(
                f"Annotation topic {topic} holds one activity, {classes[0]!r}, over {given_n} given; a model "
                "tells classes apart, so give recordings of at least one other activity too (several files, "
                "folders or globs at once: the classes are every label found in them)."
            )
        for t in order[order.index(topic) + 1 :]:
            reasons[t] = f"a String topic, not the annotation ({topic} is)"
        reasons[topic] = "annotation: " + ", ".join(f"{c} {seconds.get(c, 0.0):.1f} s" for c in classes)
        if unlabelled:
            reasons[topic] += "; no class, not annotated: " + ", ".join(
                f"{lab!r} {s:.1f} s" for lab, s in sorted(unlabelled.items(), key=lambda kv: -kv[1])
            )
        missing = tuple(p for p in paths if topic not in metas[p].topics)
        return AnnotationChoice(topic, classes, seconds, reasons, missing)
    found = "; ".join(f"{t} ({reasons[t].removeprefix('not the annotation: ')})" for t in order)
    raise ProfileError(
        f"annotation: none of the recordings has a topic of activity labels"
        f"{' (their String topics: ' + found + ')' if found else ' (they have no std_msgs/String topic)'}. "
        f"Record the activity as std_msgs/String on {STANDARD_TOPIC} (a message at each change, or one at the "
        "start of a run that is all one activity), or name the topic that holds it with --annotation TOPIC.",
        param="annotation",
    )
