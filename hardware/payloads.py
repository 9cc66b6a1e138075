"""The hardware's plain data as protocol payloads and back: poses, arm results, scenes."""

from __future__ import annotations

from dataclasses import asdict, fields

from .arm import ArmResult
from .bodies import BodySpec, Placement, Pose, WorldSettings

_POSE_FIELDS = ("x", "y", "angle", "level", "stored", "width", "height", "held")


def pose_payload(pose: Pose) -> dict:
    return {name: getattr(pose, name) for name in _POSE_FIELDS}


def pose_from(name: str, payload: dict) -> Pose:
    return Pose(name=name, **{k: payload[k] for k in _POSE_FIELDS if k in payload})


def poses_from(payload: dict) -> dict[str, Pose]:
    return {name: pose_from(name, p) for name, p in payload.items()}


def result_payload(result: ArmResult) -> dict:
    """The fields of a `result` message (type and id apart)."""
    return {"command": result.command, "body": result.body,
            "poses": {n: pose_payload(p) for n, p in result.poses.items()},
            "fell": dict(result.fell), "brushed": list(result.brushed),
            "at_rest": bool(result.at_rest), "sim_time": float(result.sim_time)}


def result_from(message: dict) -> ArmResult:
    return ArmResult(message["command"], message.get("body"), poses_from(message["poses"]),
                     dict(message.get("fell", {})), tuple(message.get("brushed", ())),
                     bool(message.get("at_rest", True)), float(message.get("sim_time", 0.0)))


def scene_payload(bodies: list[BodySpec], placements: list[Placement],
                  settings: WorldSettings | None = None) -> dict:
    scene = {"bodies": [asdict(b) for b in bodies],
             "placements": [asdict(p) for p in placements]}
    if settings is not None:
        scene["settings"] = {**asdict(settings), "reach": list(settings.reach)}
    return scene


def scene_from(payload: dict) -> tuple[list[BodySpec], list[Placement], WorldSettings]:
    """ValueError when the scene describes no possible world (the world's own checks)."""
    bodies = [BodySpec(**b) for b in payload["bodies"]]
    placements = [Placement(**p) for p in payload.get("placements", ())]
    given = dict(payload.get("settings", {}))
    if "reach" in given:
        given["reach"] = tuple(given["reach"])
    known = {f.name for f in fields(WorldSettings)}
    return bodies, placements, WorldSettings(**{k: v for k, v in given.items() if k in known})
