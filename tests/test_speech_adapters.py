"""Speech adapters: console, log, espeak, and the pocketsphinx adapter's parts that need
no audio (settings, errors, grammar text, self-hearing guard). Audio: test_asr_audio.py."""

from __future__ import annotations

import importlib.util
import io
import math
import queue
import shutil
import subprocess
import threading
import time
import wave
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from adapters.base import AdapterContext, FatalAdapterError, NotReady, RecordingBus
from adapters.messages import (
    SUFFIX_FSM_STATE,
    SUFFIX_HEARD,
    SUFFIX_SAY,
    SUFFIX_SPEAKING,
    Say,
    Speaking,
    StateChanged,
    Utterance,
)
from adapters.speech.console import ConsoleSettings, ConsoleSpeechIn
from adapters.speech.espeak import EspeakSettings, EspeakSpeechOut
from adapters.speech.log import LogSettings, LogSpeechOut, speech_seconds
from adapters.speech.sphinx import SphinxSettings, SphinxSpeechIn
from adapters.speech.sphinx.audio import audio_info, read_chunks, read_pcm, resample
from adapters.speech.sphinx.guard import OPEN, SPEAKING, TAIL, SpeakingGuard
from adapters.speech.sphinx.jsgf import drop_words, grammar_from_phrases
from adapters.speech.sphinx.rejection import Rejection, Scores
from fsm import commands
from tests.conftest import REPO

HAVE_SPHINX = importlib.util.find_spec("pocketsphinx") is not None
HAVE_ESPEAK = shutil.which("espeak-ng") is not None


def context(time_scale: float = 1.0) -> AdapterContext:
    """What app/wiring.py hands the adapters, built from fsm.commands."""
    langs = ("en", "pt")

    def parse(text: str) -> tuple[str | None, str | None]:
        intent = commands.parse(text, langs)
        return (intent.name, intent.argument) if intent else (None, None)

    return AdapterContext(
        lang="en", languages=langs, time_scale=time_scale,
        grammar_phrases=tuple(commands.phrases(langs)), grammar_jsgf=commands.jsgf("en"),
        parse_intent=parse,
    )


def wait_until(cond: Callable[[], bool], timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.01)


# --------------------------------------------------------------------------- console


class _Pipe(io.StringIO):
    """A text stdin fed line by line from the test (blocks like a terminal)."""

    def __init__(self) -> None:
        super().__init__()
        self._lines: queue.Queue[str] = queue.Queue()

    def feed(self, line: str) -> None:
        self._lines.put(line)

    def readline(self, size: int | None = -1) -> str:  # type: ignore[override]
        return self._lines.get()

    def __iter__(self) -> Iterator[str]:  # type: ignore[override]
        while True:
            line = self.readline()
            if not line:
                return
            yield line


def test_console_publishes_typed_lines_and_prints_the_robot() -> None:
    bus = RecordingBus()
    stdin, stdout = _Pipe(), io.StringIO()
    adapter = ConsoleSpeechIn(ConsoleSettings(), bus, context(), stdin=stdin, stdout=stdout)
    adapter.setup()
    try:
        assert "speech_in" in bus.alive
        stdin.feed("Do you know this movement?\n")
        stdin.feed("   \n")  # blank lines are not utterances
        stdin.feed("?\n")  # help lists the phrases
        stdin.feed("começa\n")
        wait_until(lambda: len(bus.messages(SUFFIX_HEARD)) == 2)
        heard = bus.messages(SUFFIX_HEARD)
        assert heard == [
            Utterance(text="Do you know this movement?", source="console"),
            Utterance(text="começa", source="console"),
        ]
        bus.publish(SUFFIX_SAY, Say(text="Show me!", lang="en", id="query_watch-1"))
        bus.publish(SUFFIX_FSM_STATE,
                    StateChanged(t=1.0, state="record", previous="imitate", trigger="query"))
        wait_until(lambda: "[imitate -> record (query)]" in stdout.getvalue())
        out = stdout.getvalue()
        assert "naomi: Show me!" in out
        assert "do you know this movement" in out  # the help line
        stdin.feed("")  # EOF
        wait_until(adapter.eof.is_set)
        bus.publish(SUFFIX_SAY, Say(text="Still here", lang="en", id="x-2"))
        wait_until(lambda: "naomi: Still here" in stdout.getvalue())  # prints after EOF
    finally:
        adapter.close()


def test_console_handles_eof_and_missing_stdin_without_spinning() -> None:
    bus = RecordingBus()
    out = io.StringIO()
    adapter = ConsoleSpeechIn(ConsoleSettings(), bus, context(), stdin=io.StringIO(""),
                              stdout=out)
    t0 = time.process_time()
    adapter.setup()
    wait_until(adapter.eof.is_set)
    time.sleep(0.3)
    assert time.process_time() - t0 < 0.25  # no busy loop after EOF
    adapter.close()
    closed = io.StringIO()
    closed.close()
    other = ConsoleSpeechIn(ConsoleSettings(), bus, context(), stdin=closed, stdout=out)
    other.setup()
    assert other.eof.is_set()
    other.close()
    assert bus.messages(SUFFIX_HEARD) == []


def _popen(args: list[str]) -> subprocess.Popen[str]:
    from tests.procs import NAOMI, env

    return subprocess.Popen(
        [*NAOMI, *args], cwd=str(REPO), env=env(), stdin=subprocess.PIPE,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )


class _Output:
    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.lines: list[str] = []
        self.proc = proc
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while not any(text in line for line in list(self.lines)):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"{text!r} not printed:\n" + "\n".join(self.lines))
            time.sleep(0.05)


def _stop(proc: subprocess.Popen[str]) -> int:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)
    for f in (proc.stdin, proc.stdout):
        if f is not None:
            f.close()
    return int(proc.returncode)


def test_console_runs_as_its_own_process_over_zenoh(tmp_path: Path, port: int) -> None:
    from app.bus import Bus
    from app.config import load_config
    from tests.procs import write_config

    cfg_path = write_config(tmp_path, port)
    cfg = load_config(cfg_path)
    heard: queue.SimpleQueue[Utterance] = queue.SimpleQueue()
    with Bus(cfg, role="daemon") as bus:  # stands in for the daemon
        bus.subscribe(SUFFIX_HEARD, Utterance, heard.put)
        proc = _popen(["adapter", "speech-in", "--adapter", "console", "--config", str(cfg_path)])
        out = _Output(proc)
        try:
            out.wait_for("speech-in adapter console ready")
            assert "speech_in" in bus.alive(timeout=10.0)
            assert proc.stdin is not None
            proc.stdin.write("emergency stop!\n")
            proc.stdin.flush()
            msg = heard.get(timeout=20.0)
            assert msg == Utterance(text="emergency stop!", source="console")
            # what the robot says reaches the terminal (retry until the subscription is up)
            deadline = time.monotonic() + 20.0
            while not any("naomi: I stopped." in line for line in out.lines):
                assert time.monotonic() < deadline, "\n".join(out.lines)
                bus.publish(SUFFIX_SAY, Say(text="I stopped.", lang="en", id="estop-1"))
                time.sleep(0.3)
            proc.stdin.close()  # EOF: the adapter keeps running, no crash
            time.sleep(0.5)
            assert proc.poll() is None, "\n".join(out.lines)
        finally:
            code = _stop(proc)
    assert code == 0, "\n".join(out.lines)


# --------------------------------------------------------------------------- log


def test_log_prints_and_frames_each_line_with_speaking() -> None:
    bus = RecordingBus()
    out = io.StringIO()
    adapter = LogSpeechOut(LogSettings(), bus, context(time_scale=0.05), stdout=out)
    adapter.setup()
    try:
        assert "speech_out" in bus.alive
        bus.publish(SUFFIX_SAY, Say(text="Hello! Let's play.", lang="en", id="greet-1"))
        bus.publish(SUFFIX_SAY, Say(text="Olá!", lang="pt", id="greet-2"))
        wait_until(lambda: len(bus.messages(SUFFIX_SPEAKING)) == 4)
        states = [(m.id, m.active) for m in bus.messages(SUFFIX_SPEAKING)
                  if isinstance(m, Speaking)]
        assert states == [("greet-1", True), ("greet-1", False),
                          ("greet-2", True), ("greet-2", False)]  # one line after the other
        assert "naomi says: Hello! Let's play." in out.getvalue()
        assert "naomi says: Olá!" in out.getvalue()
    finally:
        adapter.close()


def test_log_duration_follows_the_words() -> None:
    assert speech_seconds("one two three", 180) == pytest.approx(0.3 + 1.0)
    assert speech_seconds("", 150) > 0.3
    bus = RecordingBus()
    adapter = LogSpeechOut(LogSettings(words_per_minute=60, print_lines=False), bus,
                           context(time_scale=0.1))
    adapter.setup()
    try:
        t0 = time.monotonic()
        bus.publish(SUFFIX_SAY, Say(text="a b c d e", lang="en", id="x"))
        wait_until(lambda: len(bus.messages(SUFFIX_SPEAKING)) == 2)
        assert time.monotonic() - t0 >= 0.1 * (0.3 + 5.0) * 0.9  # 5 words at 60 wpm, scaled
    finally:
        adapter.close()


def test_log_runs_as_its_own_process_over_zenoh(tmp_path: Path, port: int) -> None:
    from app.bus import Bus
    from app.config import load_config
    from tests.procs import write_config

    cfg_path = write_config(tmp_path, port, fsm={"time_scale": 0.05})
    cfg = load_config(cfg_path)
    speaking: queue.SimpleQueue[Speaking] = queue.SimpleQueue()
    with Bus(cfg, role="daemon") as bus:
        bus.subscribe(SUFFIX_SPEAKING, Speaking, speaking.put)
        proc = _popen(["adapter", "speech-out", "--adapter", "log", "--config", str(cfg_path)])
        out = _Output(proc)
        try:
            out.wait_for("speech-out adapter log ready")
            deadline = time.monotonic() + 20.0
            first: Speaking | None = None
            while first is None:
                assert time.monotonic() < deadline, "\n".join(out.lines)
                bus.publish(SUFFIX_SAY, Say(text="I know this one!", lang="en", id="rec-1"))
                try:
                    first = speaking.get(timeout=0.5)
                except queue.Empty:
                    continue
            assert (first.id, first.active) == ("rec-1", True)
            stop = speaking.get(timeout=10.0)
            assert stop.id == "rec-1"
            out.wait_for("naomi says: I know this one!")
        finally:
            code = _stop(proc)
    assert code == 0, "\n".join(out.lines)


# --------------------------------------------------------------------------- espeak


def test_espeak_missing_binary_is_not_ready_with_a_hint() -> None:
    adapter = EspeakSpeechOut(EspeakSettings(binary="no-such-espeak-ng"), RecordingBus(),
                              context())
    with pytest.raises(NotReady, match="apt install espeak-ng"):
        adapter.setup()


@pytest.mark.skipif(not HAVE_ESPEAK, reason="espeak-ng is not installed (apt install espeak-ng)")
def test_espeak_unknown_voice_is_fatal() -> None:
    adapter = EspeakSpeechOut(EspeakSettings(voice="xx-nonsense"), RecordingBus(), context())
    with pytest.raises(FatalAdapterError, match="no voice 'xx-nonsense'"):
        adapter.setup()


@pytest.mark.skipif(not HAVE_ESPEAK, reason="espeak-ng is not installed (apt install espeak-ng)")
def test_espeak_speaks_both_languages_and_reports_speaking(tmp_path: Path) -> None:
    bus = RecordingBus()
    adapter = EspeakSpeechOut(EspeakSettings(wav_dir=str(tmp_path)), bus, context())
    adapter.setup()
    try:
        assert adapter.voice_for("pt") == "pt"  # European Portuguese
        assert "--stdin" in adapter.command(Say(text="x", lang="en", id="a"))
        bus.publish(SUFFIX_SAY, Say(text="I know this one! It's airplane!", lang="en",
                                    id="recognized-1"))
        bus.publish(SUFFIX_SAY, Say(text="Não conheço este movimento; ensinas-me?", lang="pt",
                                    id="unknown/2"))  # odd ids are made file-safe
        wait_until(lambda: len(bus.messages(SUFFIX_SPEAKING)) == 4, timeout=60.0)
    finally:
        adapter.close()
    states = [(m.id, m.active) for m in bus.messages(SUFFIX_SPEAKING) if isinstance(m, Speaking)]
    assert states == [("recognized-1", True), ("recognized-1", False),
                      ("unknown/2", True), ("unknown/2", False)]
    for name in ("recognized-1.wav", "unknown_2.wav"):
        with wave.open(str(tmp_path / name), "rb") as w:
            assert w.getnframes() / w.getframerate() > 0.8, name  # real speech came out


# --------------------------------------------------------------------------- sphinx (no audio)


def test_sphinx_settings_defaults_and_bad_values() -> None:
    s = SphinxSettings()
    assert s.source == "microphone"
    assert 0.0 < s.min_confidence < 1.0
    with pytest.raises(ValueError, match="min_confidence"):
        SphinxSettings(min_confidence=1.5)
    with pytest.raises(ValueError, match="source"):
        SphinxSettings.model_validate({"source": "bluetooth"})
    with pytest.raises(ValueError, match="unknown_key"):
        SphinxSettings.model_validate({"unknown_key": 1})


def test_wav_source_errors_are_clear_and_early(tmp_path: Path) -> None:
    bus = RecordingBus()
    with pytest.raises(FatalAdapterError, match=r"speech_in\.wav is not set"):
        SphinxSpeechIn(SphinxSettings(source="wav"), bus, context()).setup()
    with pytest.raises(FatalAdapterError, match="does not exist"):
        SphinxSpeechIn(SphinxSettings(source="wav", wav=str(tmp_path / "none.wav")), bus,
                       context()).setup()
    junk = tmp_path / "junk.wav"
    junk.write_bytes(b"this is not a wav file at all")
    with pytest.raises(FatalAdapterError, match="not a readable sound file"):
        SphinxSpeechIn(SphinxSettings(source="wav", wav=str(junk)), bus, context()).setup()
    empty = tmp_path / "empty.wav"
    with wave.open(str(empty), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(16000)
    with pytest.raises(FatalAdapterError, match="holds no audio"):
        audio_info(empty)
    assert bus.alive == set()  # nothing started


def _tone(rate: int, channels: int, seconds: float, path: Path) -> np.ndarray:
    """A 440 Hz tone written as 16-bit WAV; returns the samples written (float)."""
    t = np.arange(round(seconds * rate)) / rate
    x = 0.5 * np.sin(2 * np.pi * 440.0 * t)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.repeat((x * 32767).astype("<i2"), channels).tobytes())
    return x


def test_wav_files_of_other_rates_and_channels_are_converted(tmp_path: Path) -> None:
    native = tmp_path / "native.wav"
    x = _tone(16000, 1, 1.0, native)
    pcm = read_pcm(native)
    assert pcm == (x * 32767).astype("<i2").tobytes()  # read as is, no conversion
    assert audio_info(native).native
    chunks = list(read_chunks(native, chunk_s=0.03))
    assert {len(c) for c in chunks[:-1]} == {960}
    for rate, channels in ((44100, 2), (8000, 1), (22050, 1)):
        path = tmp_path / f"{rate}-{channels}.wav"
        _tone(rate, channels, 25.0, path)  # longer than one conversion block
        info = audio_info(path)
        assert (info.rate, info.channels, info.native) == (rate, channels, False)
        y = np.frombuffer(read_pcm(path), dtype="<i2").astype(np.float64) / 32767
        assert abs(y.size - 25 * 16000) <= 1
        ref = 0.5 * np.sin(2 * np.pi * 440.0 * np.arange(y.size) / 16000)
        inner = slice(1000, y.size - 1000)  # the filter's edges aside
        assert np.max(np.abs(y[inner] - ref[inner])) < 0.01, rate  # no seams between blocks
    with pytest.raises(ValueError, match="positive"):
        resample(np.zeros(10), 0)


def test_microphone_without_a_sound_device_is_not_ready() -> None:
    try:
        import sounddevice  # type: ignore[import-untyped, import-not-found, unused-ignore]

        sounddevice.query_devices(kind="input")
    except Exception:  # no module, no PortAudio or no device: the case under test
        adapter = SphinxSpeechIn(SphinxSettings(source="microphone"), RecordingBus(), context())
        with pytest.raises(NotReady, match="stdin"):
            adapter.setup()
        return
    pytest.skip("a sound input device is present here")


@pytest.mark.skipif(not HAVE_SPHINX, reason="pocketsphinx is not installed")
def test_bad_model_paths_are_fatal(tmp_path: Path) -> None:
    from adapters.speech.sphinx import CommandRecognizer

    with pytest.raises(FatalAdapterError, match="not an acoustic model directory"):
        CommandRecognizer(SphinxSettings(model_dir=str(tmp_path)), jsgf=commands.jsgf()).setup()
    with pytest.raises(FatalAdapterError, match="does not exist"):
        CommandRecognizer(SphinxSettings(dictionary=str(tmp_path / "x.dict")),
                          jsgf=commands.jsgf()).setup()
    with pytest.raises(FatalAdapterError, match="no command grammar"):
        CommandRecognizer(SphinxSettings()).setup()
    with pytest.raises(FatalAdapterError, match="too short"):
        CommandRecognizer(SphinxSettings(end_silence_s=0.1, end_ratio=0.9),
                          jsgf=commands.jsgf()).setup()


@pytest.mark.skipif(not HAVE_SPHINX, reason="pocketsphinx is not installed")
def test_unknown_words_are_left_out_or_pronounced() -> None:
    from adapters.speech.sphinx import CommandRecognizer

    grammar = ("#JSGF V1.0;\ngrammar t;\npublic <command> = <a> | <b>;\n"
               "<a> = stop | zorblax now;\n<b> = frobnicate;\n")
    rec = CommandRecognizer(SphinxSettings(pronunciations={"frobnicate": "F R AA B N IH K EY T"}),
                            jsgf=grammar)
    rec.setup()
    assert rec.dropped_words == ["zorblax"]
    assert "zorblax" not in rec.grammar
    assert "frobnicate" in rec.grammar


def test_grammar_text_helpers() -> None:
    g = "#JSGF V1.0;\ngrammar t;\npublic <command> = <a>;\n<a> = yes please | no | maybe so;\n"
    dropped = drop_words(g, {"maybe"})
    assert "<a> = yes please | no;" in dropped
    with pytest.raises(FatalAdapterError, match="every phrase"):
        drop_words("<a> = maybe;\n", {"maybe"})
    with pytest.raises(FatalAdapterError, match="pronunciations"):
        drop_words("<a> = (maybe | no) yes;\n", {"maybe"})
    kw = grammar_from_phrases(["stop", "call it {name}", "let's go", "emergency stop"])
    assert "public <command> = stop | let's go | emergency stop;" in kw
    assert grammar_from_phrases(["show {name}"]) == ""


def test_speaking_guard_mutes_while_speaking_and_keeps_the_tail() -> None:
    now = [100.0]
    guard = SpeakingGuard(tail_s=0.5, max_s=30.0, clock=lambda: now[0])
    assert guard.state() == OPEN and not guard.muted()
    guard.on_speaking(Speaking(t=1.0, id="a", active=True))
    assert guard.state() == SPEAKING
    now[0] += 10.0
    assert guard.state() == SPEAKING
    guard.on_speaking(Speaking(t=2.0, id="a", active=False))
    assert guard.state() == TAIL and guard.muted()  # the echo: pre-roll only
    now[0] += 0.49
    assert guard.state() == TAIL
    now[0] += 0.02
    assert guard.state() == OPEN
    guard.on_speaking(Speaking(t=3.0, id="b", active=True))  # a start that never stops
    now[0] += 31.0
    assert guard.state() == TAIL  # expires now, then the tail
    now[0] += 0.6
    assert guard.state() == OPEN


def test_rejection_rule_names_the_threshold_that_failed() -> None:
    s = SphinxSettings(min_confidence=0.5, score_mid=-20.0, score_scale=2.0, score_weights={},
                       min_word_score=-50.0, max_unexplained=0.3, strict_min_confidence=0.9,
                       strict_score_mid=None, strict_score_scale=None,
                       strict_score_weights=None, strict_min_word_score=-30.0,
                       strict_max_unexplained=0.1, max_outside=0.3, strict_max_outside=0.1)
    rule = Rejection(s)
    good = Scores(100, phone_ratio=-10.0, worst_word=-20.0, unexplained=0.0)
    assert rule.confidence(good) == pytest.approx(1 / (1 + np.exp(-5.0)))
    assert rule.decide("show me wave", "show", good).accepted
    assert rule.decide("stop", "stop", good).accepted  # strict, and it passes
    assert not rule.decide("", None, good).accepted
    assert "no command" in rule.decide("what", None, good).reason
    weak = Scores(100, phone_ratio=-19.0, worst_word=-20.0, unexplained=0.0)  # conf 0.62
    assert rule.decide("show me wave", "show", weak).accepted
    d = rule.decide("stop", "stop", weak)
    assert not d.accepted and "strict 0.9" in d.reason
    forced = Scores(100, phone_ratio=-10.0, worst_word=-40.0, unexplained=0.0)
    assert rule.decide("show me wave", "show", forced).accepted
    assert "worst word" in rule.decide("cancel", "cancel", forced).reason
    hidden = Scores(100, phone_ratio=-10.0, worst_word=-20.0, unexplained=0.2)
    assert rule.decide("show me wave", "show", hidden).accepted
    assert "unexplained" in rule.decide("yes", "yes", hidden).reason
    around = Scores(100, phone_ratio=-10.0, worst_word=-20.0, unexplained=0.0, outside=0.2)
    assert rule.decide("show me wave", "show", around).accepted
    assert "outside 0.20 > strict 0.1" in rule.decide("yes", "yes", around).reason
    assert "outside" in rule.decide("show me wave", "show", replace(around, outside=0.5)).reason
    assert rule.confidence(Scores.empty()) == 0.0


def test_unexplained_counts_loud_silence_but_not_a_words_own_edges() -> None:
    """The search ends a word a few frames before its smoothed level falls: those
    frames are the word's (EDGE_FRAMES); a loud second after it is speech the grammar
    had no words for."""
    from adapters.speech.sphinx.decoders import Decoded, Segment
    from adapters.speech.sphinx.rejection import EDGE_FRAMES, score

    def decoded(sil_end: int) -> Decoded:
        words = (Segment("<sil>", 0, 19, -100.0), Segment("freeze", 20, 59, -400.0),
                 Segment("<sil>", 60, sil_end, -100.0))
        phones = (Segment("SIL", 0, 19, -100.0), Segment("F", 20, 59, -300.0),
                  Segment("SIL", 60, sil_end, -100.0))
        return Decoded("freeze", words, phones, sil_end + 1)

    quiet, loud = 10.0, 70.0
    # the level lags the word by EDGE_FRAMES - 1 frames, then the room is quiet
    lagging = [quiet] * 20 + [loud] * (40 + EDGE_FRAMES - 1) + [quiet] * 40
    sc = score(decoded(len(lagging) - 1), lagging)
    assert sc.unexplained == 0.0
    assert sc.worst_word == pytest.approx(-100.0 / 40)
    assert score(decoded(len(lagging) - 1), lagging, edge=0).unexplained > 0.1
    # out-of-grammar speech after the command: a loud second called silence
    hidden = [quiet] * 20 + [loud] * 140
    assert score(decoded(len(hidden) - 1), hidden).unexplained > 0.6


def test_english_scores_compare_the_grammar_with_the_everyday_word_search() -> None:
    """Chatter forced onto "freeze" while the everyday-word search heard other words
    explaining the same frames far better; a command it heard as the same word."""
    from adapters.speech.sphinx.decoders import Decoded, Segment
    from adapters.speech.sphinx.rejection import score

    words = (Segment("<sil>", 0, 19, -100.0), Segment("freeze", 20, 59, -1200.0),
             Segment("<sil>", 60, 79, -100.0))
    phones = (Segment("SIL", 0, 19, -100.0), Segment("F", 20, 59, -600.0),
              Segment("SIL", 60, 79, -100.0))
    levels = [10.0] * 20 + [70.0] * 40 + [10.0] * 20
    chatter = (Segment("<s>", 0, 19, -100.0), Segment("ice", 20, 39, -200.0),
               Segment("cream", 40, 59, -200.0), Segment("</s>", 60, 79, -100.0))
    heard = (Segment("<s>", 0, 19, -100.0), Segment("freeze(2)", 21, 58, -1100.0),
             Segment("<sil>", 59, 79, -150.0))
    forced = score(Decoded("freeze", words, phones, 80, (5, 0, 0), chatter), levels)
    right = score(Decoded("freeze", words, phones, 80, (5, 0, 0), heard), levels)
    assert forced.english_ratio == pytest.approx((-1200.0 + 400.0) / 40)
    assert forced.english_overlap == 0.0
    assert right.english_overlap == 1.0 and right.english_ratio > forced.english_ratio
    off = score(Decoded("freeze", words, phones, 80, (5, 0, 0)), levels)  # word_search 0
    assert (off.english_ratio, off.english_overlap) == (0.0, 0.0)
    assert off.phone_ratio == forced.phone_ratio


@pytest.mark.skipif(not HAVE_SPHINX, reason="pocketsphinx is not installed")
def test_everyday_word_search_vocabulary_and_bad_language_model(tmp_path: Path) -> None:
    from adapters.speech.sphinx import CommandRecognizer
    from adapters.speech.sphinx.decoders import (
        default_dictionary,
        default_lm,
        english_words,
        frequent_words,
    )

    common = frequent_words(default_lm(), default_dictionary(), 50)
    assert len(common) == 50 and common[0] == "the" and {"and", "you"} <= set(common)
    # the shipped list is the same ranking (read, not computed, at start-up)
    assert english_words(default_lm(), default_dictionary(), 50) == common
    bad = tmp_path / "model.lm"
    bad.write_text("not a language model\n")
    with pytest.raises(FatalAdapterError, match="general_lm"):
        CommandRecognizer(SphinxSettings(general_lm=str(bad)), jsgf=commands.jsgf()).setup()
    with pytest.raises(FatalAdapterError, match="general_lm"):
        CommandRecognizer(SphinxSettings(general_lm=str(tmp_path / "none.lm")),
                          jsgf=commands.jsgf()).setup()


def test_sphinx_adapter_has_the_app_grammar_from_the_context() -> None:
    ctx = context()
    adapter = SphinxSpeechIn(SphinxSettings(source="stdin"), RecordingBus(), ctx,
                             stream=io.BytesIO())
    assert adapter.recognizer._jsgf == commands.jsgf("en")
    assert "do you know this movement" in ctx.grammar_phrases


def test_rejection_curve_is_fitted_and_thresholds_tuned_per_group_under_the_limits(
) -> None:
    from adapters.speech import asr_eval as ev
    from adapters.speech.sphinx.recognizer import Recognition
    from adapters.speech.synthetic import Voice

    def outcome(intent: str | None, hyp: str, ratio: float, outside: float = 0.0,
                phones: int = 4) -> ev.Outcome:
        clip = ev.Clip(hyp, intent, None, Voice("en-us", 160), "quiet", 0.5,
                       np.zeros(0, dtype=np.int16), 0, 16000, 32000)
        sc = Scores(10 * phones, ratio, ratio, 0.0, outside=outside, phones=phones)
        r = Recognition(hyp, hyp, None, None, 1.0, True, 0.5, 1.0, 1.1, 0.01, 100, sc)
        return ev.Outcome(clip, [r], 0.01)

    def parse(text: str) -> tuple[str | None, str | None]:
        intent = commands.parse(text)
        return (intent.name, intent.argument) if intent else (None, None)

    rng = np.random.default_rng(0)
    outcomes = (
        [outcome("stop", "stop", -8.0 + rng.normal(0, 2)) for _ in range(20)]
        + [outcome("show", "show me wave", -15.0 + rng.normal(0, 2), phones=9)
           for _ in range(20)]
        # chatter forced onto commands: worse paths, speech left around the words
        + [outcome(None, "show me wave", -30.0 + rng.normal(0, 3), 0.4, phones=9)
           for _ in range(30)]
        + [outcome(None, "stop", -25.0 + rng.normal(0, 3), 0.3) for _ in range(30)]
        + [outcome(None, "stop", -9.0)]  # one sounds like a clear "stop"
        + [outcome(None, "", -math.inf) for _ in range(340)]
    )
    # limits: chatter as a command 2 of 421 (0.5 %), as a strict intent 1 (0.25 %)
    open_gates = SphinxSettings(max_outside=1.0, strict_max_outside=1.0)
    chosen, s = ev.tune_settings(outcomes, open_gates, parse, features=("outside", "phones"))
    assert chosen.score_scale > 0 and chosen.score_weights["outside"] < 0
    assert (chosen.max_outside, chosen.strict_max_outside) == (1.0, 1.0)  # kept
    assert s.chatter_accepted <= 2 and s.chatter_strict <= 1
    assert s.correct >= 30, s.missed
    rule = Rejection(chosen)
    assert rule.decide("stop", "stop", Scores(40, -6.0, -6.0, 0.0, phones=4)).accepted
    assert not rule.decide("stop", "stop", Scores(40, -25.0, -25.0, 0.0, outside=0.3,
                                                  phones=4)).accepted
    assert not rule.decide("show me wave", "show", Scores(90, -30.0, -30.0, 0.0, outside=0.4,
                                                          phones=9)).accepted
    # with the gates, the chatter that leaves speech around its words is out before
    # the fit: only the clear "stop" is left to the curve, and every command is heard
    gated, g = ev.tune_settings(outcomes, SphinxSettings(max_outside=0.1,
                                                         strict_max_outside=0.1), parse)
    assert g.chatter_accepted <= 1 and g.correct >= 39, g.missed
    assert not Rejection(gated).decide("stop", "stop", Scores(40, -6.0, -6.0, 0.0,
                                                              outside=0.3, phones=4)).accepted
    with pytest.raises(ValueError, match="right commands and chatter"):
        ev.tune_settings([outcome("stop", "stop", -8.0)] * 3, SphinxSettings(), parse)


def test_separation_sets_right_commands_against_chatter_forced_onto_a_command() -> None:
    from adapters.speech import asr_eval as ev
    from adapters.speech.sphinx.recognizer import Recognition
    from adapters.speech.synthetic import Voice

    def outcome(intent: str | None, hyp: str, ratio: float, kind: str) -> ev.Outcome:
        clip = ev.Clip(hyp, intent, None, Voice("en-us", 160, 50, kind), "quiet", 0.5,
                       np.zeros(0, dtype=np.int16), 0, 16000, 32000)
        sc = Scores(40, ratio, ratio, 0.0, phones=4, english_ratio=ratio / 2)
        r = Recognition(hyp, hyp, None, None, 1.0, True, 0.5, 1.0, 1.1, 0.01, 100, sc)
        return ev.Outcome(clip, [r], 0.01)

    def parse(text: str) -> tuple[str | None, str | None]:
        intent = commands.parse(text)
        return (intent.name, intent.argument) if intent else (None, None)

    outcomes = (
        [outcome("stop", "stop", -float(i), "male") for i in range(1, 12)]  # -1 … -11
        + [outcome("stop", "start", -2.0, "male")]  # a wrong command: on neither side
        + [outcome(None, "stop", -20.0 - i, "male") for i in range(11)]  # -20 … -30
        + [outcome(None, "hello there", -1.0, "male")]  # parses to nothing: left out
        + [outcome("stop", "stop", -math.inf, "child"), outcome("stop", "stop", -4.0, "child")]
    )
    male = ev.separation(outcomes, parse, voice="male")
    assert (male.n_right, male.n_chatter) == (11, 11)
    assert male.right_median == pytest.approx(-6.0) and male.right_p10 == pytest.approx(-10.0)
    assert male.chatter_median == pytest.approx(-25.0)
    assert male.chatter_p90 == pytest.approx(-21.0)
    assert ev.separation(outcomes, parse, "english_ratio", "male").right_median == (
        pytest.approx(-3.0))
    child = ev.separation(outcomes, parse, voice="child")  # the -inf one is left out
    assert (child.n_right, child.right_median, child.n_chatter) == (1, -4.0, 0)
    assert math.isnan(child.chatter_median)
    assert ev.separation(outcomes, parse).n_right == 12


def test_rejection_weights_are_named_scores() -> None:
    weighed = SphinxSettings(score_weights={"outside": -10.0})
    plain = Scores(40, -20.0, -20.0, 0.0, phones=4)
    around = Scores(40, -20.0, -20.0, 0.0, outside=0.5, phones=4)
    assert Rejection(weighed).confidence(around) < Rejection(weighed).confidence(plain)
    assert Rejection(SphinxSettings()).confidence(plain) > 0.0
    own = SphinxSettings(score_weights={}, strict_score_mid=-10.0, strict_score_weights=None)
    assert Rejection(own).confidence(plain, strict=True) < Rejection(own).confidence(plain)
    assert Rejection(own).decide("stop", "stop", plain).confidence == pytest.approx(
        Rejection(own).confidence(plain, strict=True))
    with pytest.raises(ValueError, match="score_weights"):
        SphinxSettings(score_weights={"loudness": 1.0})
