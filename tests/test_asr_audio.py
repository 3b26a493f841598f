"""Speech recognition on real audio: espeak-ng voices, babble, the pocketsphinx path.

A CI subset of what ``bench/asr.py`` measures (see :mod:`adapters.speech.asr_eval`):
one phrase per intent in quiet and in babble at 20 dB SNR, with 0.5 s of leading
silence and with none, and a dozen held-out chatter sentences (both voices, in quiet
and in babble); each command phrase is spoken by one of two held-out voices in quiet
and by the other in babble (the voices take turns phrase by phrase), so both voices
meet every condition. The assertions are
floors that hold with margin on this machine's espeak-ng/pocketsphinx (the report is
printed with ``-s``), not the targets: the benchmark measures those on the whole
corpus.
"""

from __future__ import annotations

import functools
import json
import os
import queue
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from adapters.base import AdapterContext, RecordingBus
from adapters.messages import SUFFIX_HEARD, SUFFIX_SPEAKING, Speaking, Utterance
from adapters.speech import asr_eval as ev
from adapters.speech import synthetic as syn
from adapters.speech.sphinx import CommandRecognizer, SphinxSettings, SphinxSpeechIn
from adapters.speech.sphinx.rejection import Rejection
from fsm import commands
from tests.conftest import REPO


def _missing() -> str | None:
    reason = syn.espeak_missing()
    if reason:
        return reason
    try:
        import pocketsphinx  # noqa: F401
        import soundfile  # noqa: F401
    except ImportError as err:
        return f"{err.name} is not installed (pip install 'naomi[asr]')"
    return None


REASON = _missing()
pytestmark = [
    pytest.mark.audio,
    pytest.mark.skipif(REASON is not None, reason=f"audio tests need it: {REASON}"),
]
CORPUS = REPO / "tests" / "data" / "chatter"
VOICES = ev.HELDOUT_VOICES[:2]
STRICT = SphinxSettings().strict_intents


#: Lenient thresholds for the tests of the plumbing (publishing, the robot's voice, the
#: CLI): the defaults reject a good part of the right hypotheses (docs/speech.md), which
#: the tests below measure; these tests are about what happens to a command once heard.
LENIENT: dict[str, object] = {
           "min_confidence": 0.5, "score_mid": -30.0, "score_scale": 3.0, "score_weights": {},
           "min_word_score": -60.0, "max_unexplained": 0.35, "max_outside": 1.0,
           "strict_min_confidence": 0.5, "strict_min_word_score": -60.0,
           "strict_max_unexplained": 0.35, "strict_max_outside": 1.0}
LENIENT_SET = [arg for k, v in LENIENT.items() for arg in ("--set", f"speech_in.{k}={v}")]


@functools.lru_cache(maxsize=4096)
def parse(text: str) -> tuple[str | None, str | None]:
    intent = commands.parse(text, ("en", "pt"))
    return (intent.name, intent.argument) if intent else (None, None)


def recognizer(settings: SphinxSettings | None = None) -> CommandRecognizer:
    """The recogniser as the application builds it (grammar and parser from fsm)."""
    rec = CommandRecognizer(settings or SphinxSettings(), jsgf=commands.jsgf("en"),
                            parse_intent=parse)
    rec.setup()
    return rec


def context() -> AdapterContext:
    return AdapterContext(
        grammar_jsgf=commands.jsgf("en"),
        grammar_phrases=tuple(commands.phrases(("en", "pt"))),
        parse_intent=parse,
    )


@pytest.fixture(scope="session")
def noises() -> ev.Noises:
    return ev.Noises([t for t, _ in ev.read_corpus(CORPUS / "babble.txt")], seed=5)


def turns(items: Sequence[ev.Item], conditions: list[tuple[str, float]], noises: ev.Noises,
          seed: int, first: int = 0) -> list[ev.Clip]:
    """The clips of ``items`` in ``conditions``, the voices taking turns item by item
    (the ``first``-th voice says the first item)."""
    clips: list[ev.Clip] = []
    for k, voice in enumerate(VOICES):
        mine = items[(k - first) % len(VOICES) :: len(VOICES)]
        clips += ev.make_clips(mine, [voice], conditions, noises, seed=seed + k)
    return clips


@pytest.fixture(scope="session")
def default_recognizer() -> CommandRecognizer:
    return recognizer()


@pytest.fixture(scope="session")
def outcomes(noises: ev.Noises, default_recognizer: CommandRecognizer,
             ) -> dict[str, list[ev.Outcome]]:
    cmds = ev.command_items(commands.PHRASES["en"], per_intent=1)
    chatter: list[ev.Item] = [
        (t, None, None) for t, _ in ev.read_corpus(CORPUS / "heldout.txt")[::16]]
    out: dict[str, list[ev.Outcome]] = {}
    for first, cond in enumerate(("quiet", "babble20")):
        clips = turns(cmds, [(cond, 0.5), (cond, 0.0)], noises, seed=1, first=first)
        out[cond] = list(ev.decode(default_recognizer, clips))
    out["chatter"] = list(ev.decode(default_recognizer, ev.make_clips(
        chatter, VOICES, ev.CHATTER_CONDITIONS, noises, seed=2)))
    return out


def report(name: str, s: ev.Summary) -> str:
    return (f"{name}: commands right {s.correct}/{s.commands}, wrong {s.wrong}, chatter "
            f"accepted {s.chatter_accepted}/{s.chatter} (strict {s.chatter_strict}), latency "
            f"p50 {s.latency_ms(50):.0f} ms p95 {s.latency_ms(95):.0f} ms; missed {s.missed}; "
            f"false alarms {s.false_alarms}")


def test_commands_in_quiet_are_heard_with_and_without_leading_silence(
    outcomes: dict[str, list[ev.Outcome]],
) -> None:
    """In quiet, with the defaults (docs/speech.md: about 60 % of the held-out commands;
    the rejection that keeps chatter out costs the rest): well over a third of the
    commands heard, with 0.5 s of leading silence and with speech at the first sample,
    and almost none wrong."""
    for lead in (0.5, 0.0):
        s = ev.summarise([o for o in outcomes["quiet"] if o.clip.lead_s == lead], STRICT)
        print(f"\nASR quiet lead {lead}", report("", s))
        assert s.commands == len(ev.command_items(commands.PHRASES["en"], 1))
        assert {o.clip.voice for o in outcomes["quiet"]} == set(VOICES)
        assert s.correct >= 0.4 * s.commands, report(f"quiet, lead {lead} s", s)
        assert s.wrong <= 2, report(f"quiet, lead {lead} s", s)


def test_commands_in_babble_are_heard(outcomes: dict[str, list[ev.Outcome]]) -> None:
    s = ev.summarise(outcomes["babble20"], STRICT)
    print("\nASR babble 20 dB", report("", s))
    assert s.accuracy >= 0.35, report("babble", s)
    assert s.wrong <= 0.08 * s.commands, report("babble", s)


def test_chatter_is_not_taken_as_a_command(outcomes: dict[str, list[ev.Outcome]]) -> None:
    s = ev.summarise(outcomes["chatter"], STRICT)
    print("\nASR chatter", report("", s))
    assert s.chatter == 13 * len(VOICES) * len(ev.CHATTER_CONDITIONS)
    assert s.chatter_accepted <= 1, s.false_alarms
    assert s.chatter_strict == 0, s.false_alarms


def test_synthetic_speech_starts_at_the_first_sample_at_the_asked_snr(
    noises: ev.Noises,
) -> None:
    x = syn.speak("stop the robot", VOICES[0])
    env = syn.envelope(x)
    assert env[0] >= 0.01 * env.max() and env[-1] >= 0.01 * env.max()  # trimmed
    m = syn.mix(x, lead_s=1.0, tail_s=0.0, noise=noises.babble, snr_db=20.0,
                rng=np.random.default_rng(1))
    y = m.pcm.astype(np.float64)
    lead = y[: m.speech_start]
    speech = y[m.speech_start : m.speech_end]
    snr = 20 * np.log10(np.sqrt(np.mean(speech**2)) / np.sqrt(np.mean(lead**2)))
    assert 15.0 < snr < 25.0  # speech + noise over a 1 s stretch of the same noise
    with pytest.raises(ValueError, match="empty"):
        syn.speak("  ", VOICES[0])


def test_the_grammar_alone_would_force_a_match(
    noises: ev.Noises, default_recognizer: CommandRecognizer,
) -> None:
    """The failure the rejection exists for: without it, chatter becomes a command.
    (The thresholds change no boundary and no hypothesis: the same decodes, judged
    with every threshold open.)"""
    clips = list(ev.make_clips([("what a lovely day today", None, None)], ev.TUNE_VOICES,
                               [("babble20", 0.5)], noises, seed=3))
    decoded = list(ev.decode(default_recognizer, clips))
    loose = Rejection(SphinxSettings(
        min_confidence=0.0, score_mid=-1e6, min_word_score=-1e12, max_unexplained=1.0,
        max_outside=1.0, strict_max_outside=1.0,
        strict_min_confidence=0.0, strict_score_mid=-1e6,
        strict_min_word_score=-1e12, strict_max_unexplained=1.0))
    assert [a for o in decoded for a in o.accepted(loose, parse)]  # always something
    assert not [a for o in decoded for a in o.accepted()]


def test_keyword_list_grammar_when_no_jsgf_is_given() -> None:
    rec = CommandRecognizer(SphinxSettings(**LENIENT), phrases=commands.phrases(["en"]),
                            parse_intent=parse)
    rec.setup()
    assert "<slot>" not in rec.grammar  # slot phrases cannot be keywords
    assert "call it off" in rec.grammar
    pcm = syn.mix(syn.speak("what movement is this", VOICES[1]), lead_s=0.0).pcm
    assert [r.intent for r in rec.decode_pcm(pcm.tobytes()) if r.accepted] == ["query"]


def room(seconds: float) -> bytes:
    """A quiet room: white noise of RMS 30 (16-bit)."""
    x = np.random.default_rng(0).normal(0.0, 30.0, round(seconds * 16000))
    return x.astype("<i2").tobytes()


def write(path: Path, text: str, voice: syn.Voice, lead_s: float = 0.5) -> Path:
    syn.write_wav(str(path), syn.mix(syn.speak(text, voice), lead_s=lead_s).pcm)
    return path


def test_adapter_publishes_utterances_from_a_wav_file(
    tmp_path: Path, noises: ev.Noises,
) -> None:
    voice = VOICES[1]
    said = (("show me airplane", 0.0), ("my favourite colour is blue", 0.5),
            ("show me big wave", 0.5))
    pcm = np.concatenate([next(ev.make_clips([(t, None, None)], [voice], [("quiet", lead)],
                                              noises, seed=1)).pcm for t, lead in said])
    wav = tmp_path / "session.wav"
    syn.write_wav(str(wav), pcm)
    bus = RecordingBus()
    adapter = SphinxSpeechIn(SphinxSettings(source="wav", wav=str(wav), realtime=False,
                                            **LENIENT), bus, context())
    adapter.setup()
    try:
        assert adapter.finished.wait(60.0)
    finally:
        adapter.close()
    heard = [m for m in bus.messages(SUFFIX_HEARD) if isinstance(m, Utterance)]
    assert [m.text for m in heard] == ["show me airplane", "show me big wave"]
    for m in heard:
        assert (m.source, m.lang) == ("pocketsphinx", "en")
        assert m.confidence is not None and 0.5 <= m.confidence <= 1.0
    assert adapter.rejected >= 1
    assert "speech_in" in bus.alive


def test_adapter_ignores_the_robot_and_hears_a_child_who_answers_at_once() -> None:
    """Audio while speech/speaking is active is dropped; a command spoken the moment the
    robot stops (inside the echo tail) is heard from its first sample."""
    voice = VOICES[1]
    robot = syn.mix(syn.speak("stop", voice), lead_s=0.3, tail_s=0.0).pcm.tobytes()
    child = syn.mix(syn.speak("show me big wave", voice), lead_s=0.0).pcm.tobytes()
    quiet = room(1.0)
    r_fd, w_fd = os.pipe()
    stream = open(r_fd, "rb", buffering=0)  # noqa: SIM115 - closed below
    writer = open(w_fd, "wb", buffering=0)  # noqa: SIM115
    bus = RecordingBus()
    adapter = SphinxSpeechIn(SphinxSettings(source="stdin", speaking_tail_s=0.3, **LENIENT),
                             bus, context(), stream=stream)
    adapter.setup()
    try:
        writer.write(quiet)  # the room before: the noise floor
        time.sleep(0.5)
        bus.publish(SUFFIX_SPEAKING, Speaking(t=1.0, id="say-1", active=True))
        writer.write(robot)  # the robot "hears" a command while it speaks: ignored
        time.sleep(1.0)
        assert bus.messages(SUFFIX_HEARD) == []
        bus.publish(SUFFIX_SPEAKING, Speaking(t=2.0, id="say-1", active=False))
        for i in range(0, len(child), 960):  # at once, in real time: its start falls
            writer.write(child[i : i + 960])  # inside the tail
            time.sleep(0.03)
        writer.write(room(1.0))
        deadline = time.monotonic() + 30.0
        while not bus.messages(SUFFIX_HEARD):
            assert time.monotonic() < deadline, "the command after the robot spoke was lost"
            time.sleep(0.05)
        heard = bus.messages(SUFFIX_HEARD)
        assert [m.text for m in heard if isinstance(m, Utterance)] == ["show me big wave"]
    finally:
        writer.close()
        adapter.close()
        stream.close()


def test_naomi_listen_prints_one_json_line_and_explains(tmp_path: Path) -> None:
    from tests.procs import run_cli

    cmd = write(tmp_path / "cmd.wav", "call it big wave", VOICES[0], lead_s=0.5)
    res = run_cli(["listen", "--wav", str(cmd), "--set", "speech_in.adapter=pocketsphinx",
                   *LENIENT_SET], timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 1
    got = json.loads(lines[0])
    assert set(got) == {"text", "intent", "argument", "confidence"}
    assert (got["intent"], got["argument"]) == ("name", "big wave")
    assert got["confidence"] >= 0.5
    oog = write(tmp_path / "oog.wav", "my favourite colour is blue", VOICES[0])
    res = run_cli(["listen", "--wav", str(oog), "--explain"], timeout=120)
    got = json.loads(res.stdout)
    assert (got["intent"], got["argument"], got["text"]) == (None, None, "")
    explain = got["explain"]
    assert explain and all(not e["accepted"] for e in explain)
    assert {"hypothesis", "reason", "phone_ratio", "worst_word", "unexplained",
            "outside", "phones", "words", "english_ratio", "english_overlap",
            "english_total", "english"} <= set(explain[0])
    assert explain[0]["reason"] != "accepted"


def test_naomi_listen_converts_other_rates_and_refuses_non_audio(tmp_path: Path) -> None:
    from tests.procs import run_cli

    wav = tmp_path / "espeak.wav"  # espeak-ng's own 22050 Hz file, with digital silence
    subprocess.run(["espeak-ng", "-v", "en-gb", "-s", "145", "-w", str(wav),
                    "show me airplane"], check=True, capture_output=True)
    res = run_cli(["listen", "--wav", str(wav), "--all"], timeout=120)
    assert res.returncode == 0, res.stderr
    lines = [json.loads(line) for line in res.stdout.splitlines()]
    assert lines and all(set(g) == {"text", "intent", "argument", "confidence"} for g in lines)
    from adapters.speech.sphinx.audio import audio_info, read_pcm

    assert audio_info(wav).rate == 22050
    assert abs(len(read_pcm(wav)) / 2 / 16000 - audio_info(wav).frames / 22050) < 0.01
    bad = tmp_path / "notes.wav"
    bad.write_text("not audio at all\n")
    res = run_cli(["listen", "--wav", str(bad)], timeout=60)
    assert res.returncode == 1
    assert "not a readable sound file" in res.stderr


def test_speech_in_stdin_adapter_runs_as_its_own_process(tmp_path: Path, port: int) -> None:
    """``… | naomi adapter speech-in --stdin`` over real Zenoh on loopback."""
    from app.bus import Bus
    from app.config import load_config
    from tests.procs import NAOMI, env, write_config

    pcm = syn.mix(syn.speak("show me big wave", VOICES[0]), lead_s=0.5).pcm.tobytes()
    cfg_path = write_config(tmp_path, port,
                            speech_in={"adapter": "pocketsphinx", "source": "stdin", **LENIENT})
    cfg = load_config(cfg_path)
    heard: queue.SimpleQueue[Utterance] = queue.SimpleQueue()
    with Bus(cfg, role="daemon") as bus:
        bus.subscribe(SUFFIX_HEARD, Utterance, heard.put)
        proc = subprocess.Popen(
            [*NAOMI, "adapter", "speech-in", "--stdin", "--config", str(cfg_path),
             *LENIENT_SET],
            cwd=str(REPO), env=env(), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        try:
            assert proc.stdin is not None
            deadline = time.monotonic() + 60.0
            while "speech_in" not in bus.alive(timeout=1.0):
                assert time.monotonic() < deadline and proc.poll() is None
            proc.stdin.write(pcm)
            proc.stdin.flush()
            try:
                msg = heard.get(timeout=60.0)
            except queue.Empty:
                proc.terminate()
                out = proc.stdout.read().decode(errors="replace") if proc.stdout else ""
                raise AssertionError(f"nothing heard; the adapter said: {out[-2000:]}") from None
            assert (msg.text, msg.source) == ("show me big wave", "pocketsphinx")
        finally:
            if proc.stdin is not None:
                proc.stdin.close()
            proc.terminate()
            try:
                code = proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
                code = proc.wait(10)
            if proc.stdout is not None:
                proc.stdout.close()
    assert code == 0
