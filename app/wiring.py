"""Which adapter implements each part of the contract, from the configuration.

``adapter: none`` builds nothing: another process handles that part. Each adapter
module is imported only when configured, so an SDK that is not installed matters only
to the configuration that asks for it.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

from adapters.base import Adapter, AdapterContext, BusPort, ConfigError
from adapters.messages import INTENTS
from app.config import AppConfig
from fsm import commands

#: (config section, adapter name) → "module:Class".
REGISTRY: dict[tuple[str, str], str] = {
    ("robot", "sim"): "adapters.robot.sim:SimRobot",
    ("robot", "naoqi"): "adapters.robot.naoqi:NaoqiRobot",
    ("skeleton", "synthetic"): "adapters.skeleton.synthetic:SyntheticSkeleton",
    ("skeleton", "replay"): "adapters.skeleton.replay:ReplaySkeleton",
    ("skeleton", "camera"): "adapters.skeleton.camera:CameraSkeleton",
    ("speech_in", "console"): "adapters.speech.console:ConsoleSpeechIn",
    ("speech_in", "pocketsphinx"): "adapters.speech.sphinx:SphinxSpeechIn",
    ("speech_out", "log"): "adapters.speech.log:LogSpeechOut",
    ("speech_out", "espeak"): "adapters.speech.espeak:EspeakSpeechOut",
}

#: The families ``naomi adapter …`` can run, and their config sections.
FAMILIES: dict[str, str] = {
    "robot": "robot",
    "skeleton": "skeleton",
    "speech-in": "speech_in",
    "speech-out": "speech_out",
}


def adapter_context(cfg: AppConfig, movement_names: Sequence[str] = ()) -> AdapterContext:
    """What adapters are told: ids, languages, time scale, and the command grammar
    (with ``movement_names`` in its name slot, so "show me big wave" can be heard)."""
    languages = tuple(cfg.languages)
    asr_lang = getattr(cfg.speech_in, "lang", "en")
    return AdapterContext(
        robot_id=cfg.robot_id,
        prefix=cfg.prefix,
        lang=cfg.lang,
        languages=languages,
        time_scale=cfg.fsm.time_scale,
        speak=cfg.speech_out.adapter == "robot",
        grammar_phrases=tuple(commands.phrases(languages)),
        grammar_jsgf=commands.jsgf(asr_lang, names=tuple(movement_names)),
        parse_intent=lambda text: _parse(text, languages),
        grammar_help=_help(languages),
    )


def _help(languages: tuple[str, ...]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """Per intent, its phrases in every language (the canonical one of each first)."""
    out = []
    for intent in INTENTS:
        firsts: list[str] = []
        rest: list[str] = []
        for lang in languages:
            phrases = commands.intent_phrases(intent, lang)
            firsts.append(phrases[0])
            rest.extend(phrases[1:])
        out.append((intent, (" / ".join(firsts), *rest)))
    return tuple(out)


def _parse(text: str, languages: tuple[str, ...]) -> tuple[str | None, str | None]:
    intent = commands.parse(text, languages)
    return (intent.name, intent.argument) if intent else (None, None)


def build_adapter(
    section: str, cfg: AppConfig, bus: BusPort, ctx: AdapterContext, *, isolate: bool = True
) -> Adapter | None:
    """The adapter configured for ``section`` (None for ``none``/``robot`` voice).

    An adapter whose settings say ``isolate: true`` (the camera) is run in a process of
    its own, supervised by :class:`app.supervisor.AdapterProcess`, unless ``isolate``
    is False (``naomi adapter … --child``: this is that process)."""
    settings: Any = getattr(cfg, section)
    name = settings.adapter
    if section == "skeleton" and getattr(settings, "path", None):  # relative: to the config
        settings = settings.model_copy(update={"path": str(cfg.resolve(settings.path))})
    if name == "none" or (section == "speech_out" and name == "robot"):
        return None
    if (  # the console shows the robot's lines already: the log voice need not print
        section == "speech_out"
        and name == "log"
        and cfg.speech_in.adapter == "console"
        and getattr(cfg.speech_in, "show_lines", False)
    ):
        settings = settings.model_copy(update={"print_lines": False})
    target = REGISTRY.get((section, name))
    if target is None:
        raise ConfigError(f"{section}.adapter: no adapter named {name!r}")
    module_name, cls_name = target.split(":")
    module = importlib.import_module(module_name)
    cls = getattr(module, cls_name)
    if isolate and getattr(settings, "isolate", False):
        from app.supervisor import AdapterProcess

        preflight = getattr(cls, "preflight", None)
        if preflight is not None:
            preflight(settings)  # a fault no restart can mend is said here, once
        return AdapterProcess(cfg, section, bus, ctx)
    adapter: Adapter = cls(settings, bus, ctx)
    return adapter

