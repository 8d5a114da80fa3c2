"""Mutated URDFs for the fuzz test: each a (what, URDF text, tracked frame) triple.

The mutations are the mistakes a hand-edited or half-exported robot description has: a tag or
attribute missing, a limit that is NaN, infinite, inverted or not a number, a name used twice, a
loop, a chain without a moving joint, broken XML. Seeded, so every machine fuzzes the same files.
"""

from __future__ import annotations

import copy
import random
import xml.etree.ElementTree as ET
from typing import Iterator

_LIMIT_VALUES = ("nan", "NaN", "inf", "-inf", "abc", "", "1e400", "-1e400")


def _text(root: ET.Element) -> str:
    return ET.tostring(root, encoding="unicode")


def _structured(root: ET.Element, frame: str) -> Iterator[tuple[str, ET.Element, str]]:
    """The hand-picked mutations of one URDF."""
    joints = root.findall("joint")
    links = root.findall("link")
    moving = [j for j in joints if j.get("type") in ("revolute", "continuous")]
    for j in moving[:3]:
        for attr in ("lower", "upper", "velocity"):
            for value in ("nan", "inf", "abc", "-1"):
                t = copy.deepcopy(root)
                lim = next(x for x in t.findall("joint") if x.get("name") == j.get("name")).find("limit")
                if lim is not None:
                    lim.set(attr, value)
                    yield f"{j.get('name')} limit {attr}={value}", t, frame
        t = copy.deepcopy(root)
        lim = next(x for x in t.findall("joint") if x.get("name") == j.get("name")).find("limit")
        if lim is not None:
            lo, hi = lim.get("lower"), lim.get("upper")
            lim.set("lower", hi or "1"), lim.set("upper", lo or "-1")
            yield f"{j.get('name')} limits inverted", t, frame
    for tag in ("limit", "parent", "child", "origin", "axis"):
        for j in moving[:2]:
            t = copy.deepcopy(root)
            jj = next(x for x in t.findall("joint") if x.get("name") == j.get("name"))
            sub = jj.find(tag)
            if sub is not None:
                jj.remove(sub)
                yield f"{j.get('name')} without <{tag}>", t, frame
    for attr in ("name", "type"):
        t = copy.deepcopy(root)
        del t.findall("joint")[1].attrib[attr]
        yield f"a joint without {attr}", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[1].set("type", "bogus")
    yield "a joint of an unknown type", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[1].set("type", "floating")
    yield "a floating joint on the chain", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[2].set("name", joints[1].get("name"))
    yield "two joints of one name", t, frame
    t = copy.deepcopy(root)
    t.append(copy.deepcopy(links[1]))
    yield "two links of one name", t, frame
    t = copy.deepcopy(root)
    t.findall("link")[2].set("name", links[1].get("name"))
    yield "a link renamed to another's name", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[-1].find("child").set("link", links[0].get("name"))
    yield "a loop: the last joint's child is the root link", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[0].find("parent").set("link", joints[-1].find("child").get("link"))
    yield "a loop: the first joint hangs from the tip", t, frame
    t = copy.deepcopy(root)
    for j in t.findall("joint"):
        j.set("type", "fixed")
    yield "a chain of zero joints (all fixed)", t, frame
    yield "the frame is the root link (no joint between)", copy.deepcopy(root), links[0].get("name")
    yield "a frame that is not there", copy.deepcopy(root), "no_such_frame"
    t = copy.deepcopy(root)
    t.remove(t.findall("link")[3])
    yield "a link removed, its joints dangling", t, frame
    t = copy.deepcopy(root)
    t.remove(t.findall("joint")[2])
    yield "a joint removed, the tree split", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[1].find("origin").set("xyz", "nan 0 0")
    yield "an origin of NaN", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[1].find("origin").set("rpy", "0 0")
    yield "an rpy of two numbers", t, frame
    t = copy.deepcopy(root)
    t.findall("joint")[1].find("axis").set("xyz", "0 0 0")
    yield "an axis of zeros", t, frame
    t = copy.deepcopy(root)
    t.tag = "robut"
    yield "the root tag is not robot", t, frame


def mutations(text: str, frame: str, n_random: int, seed: int = 22) -> Iterator[tuple[str, str, str]]:
    """The structured mutations of the URDF `text`, then `n_random` random ones, then broken XML."""
    root = ET.fromstring(text)
    for what, tree, fr in _structured(root, frame):
        yield what, _text(tree), fr
    rng = random.Random(seed)
    for k in range(n_random):
        t = copy.deepcopy(root)
        elems = [e for e in t.iter() if e is not t]
        e = rng.choice(elems)
        move = rng.choice(("drop element", "drop attribute", "bad value", "duplicate"))
        if move == "drop attribute" and e.attrib:
            attr = rng.choice(sorted(e.attrib))
            del e.attrib[attr]
            what = f"random {k}: <{e.tag}> without {attr}"
        elif move == "bad value" and e.attrib:
            attr = rng.choice(sorted(e.attrib))
            e.set(attr, rng.choice(_LIMIT_VALUES))
            what = f"random {k}: <{e.tag}> {attr}={e.get(attr)!r}"
        elif move == "duplicate":
            parent = next(p for p in t.iter() if e in list(p))
            parent.append(copy.deepcopy(e))
            what = f"random {k}: <{e.tag}> twice"
        else:
            parent = next(p for p in t.iter() if e in list(p))
            parent.remove(e)
            what = f"random {k}: <{e.tag}> removed"
        yield what, _text(t), frame
    yield "an empty file", "", frame
    yield "truncated XML", text[: len(text) // 2], frame
    yield "not XML", "robot: arm\n", frame
