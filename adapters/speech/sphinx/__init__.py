"""Offline speech recognition with pocketsphinx, constrained to the command grammar.

``speech_in: {adapter: pocketsphinx, source: microphone|stdin|wav, …}``. Audio (16 kHz,
16-bit, mono; sound files of other formats are converted) is cut into utterances by an
energy endpointer, each utterance is decoded, while it is spoken, against the command
grammar handed over by the application (:attr:`AdapterContext.grammar_jsgf`, generated
from ``fsm/commands.py``; if it is empty, a grammar is built from the keyword list
:attr:`AdapterContext.grammar_phrases`), and out-of-grammar speech is rejected
(scored against a free phone loop and a search over everyday English words).
Recognised commands are published as ``Utterance(text, lang, confidence,
source="pocketsphinx")`` on ``speech/heard``.

One concern per module:

* :mod:`~adapters.speech.sphinx.settings` — :class:`SphinxSettings` (the config section);
* :mod:`~adapters.speech.sphinx.audio` — sound files (``soundfile``), resampling (scipy);
* :mod:`~adapters.speech.sphinx.endpoint` — where utterances begin and end;
* :mod:`~adapters.speech.sphinx.jsgf` — editing grammar text;
* :mod:`~adapters.speech.sphinx.automaton` — where words stand in the compiled grammar;
* :mod:`~adapters.speech.sphinx.decoders` — the pocketsphinx searches;
* :mod:`~adapters.speech.sphinx.rejection` — the scores and the accept/reject rule;
* :mod:`~adapters.speech.sphinx.recognizer` — :class:`CommandRecognizer`, all of the above;
* :mod:`~adapters.speech.sphinx.guard` — not hearing the robot's own voice;
* :mod:`~adapters.speech.sphinx.adapter` — :class:`SphinxSpeechIn` (microphone, stdin, file).

Sources: ``wav`` (a sound file, ``wav:`` path, played at real time by default); ``stdin``
(raw 16 kHz S16_LE mono, e.g. ``arecord -f S16_LE -r 16000 -c 1 | naomi adapter
speech-in --stdin``); ``microphone`` (the default input device through ``sounddevice``;
when the module, PortAudio or a device is missing, ``setup()`` raises ``NotReady``).

Models. pocketsphinx ships a US English acoustic model and dictionary only, so spoken
commands are English; Portuguese commands work as text (bus, console). Another model is
used by pointing ``model_dir`` at its acoustic model directory (the one holding
``mdef``, ``means``, ``feat.params``), ``dictionary`` at its pronunciation dictionary,
and ``lang`` at its language; the grammar must then be that language's
(``fsm.commands.jsgf(lang)``) and its words must be in the dictionary — grammar words
missing from it are taken from ``pronunciations`` or their phrases are left out with a
warning. The rejection thresholds must be re-calibrated for another model
(``bench/asr.py --tune``). Measured results: ``docs/speech.md``.
"""

from adapters.speech.sphinx.adapter import SphinxSpeechIn
from adapters.speech.sphinx.recognizer import CommandRecognizer, Recognition
from adapters.speech.sphinx.settings import DEFAULT_PRONUNCIATIONS, SphinxSettings

__all__ = [
    "DEFAULT_PRONUNCIATIONS",
    "CommandRecognizer",
    "Recognition",
    "SphinxSettings",
    "SphinxSpeechIn",
]
