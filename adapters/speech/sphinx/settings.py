"""``speech_in: {adapter: pocketsphinx, …}``: the settings of the recogniser and adapter."""

from __future__ import annotations

from typing import Final, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

#: Words of the command grammar that the default CMU dictionary lacks.
DEFAULT_PRONUNCIATIONS: Final[dict[str, str]] = {
    "nao": "N AW",
    "unfreeze": "AH N F R IY Z",
}

#: The scores besides the path ratio that the confidence may weigh (``score_weights``;
#: see :mod:`adapters.speech.sphinx.rejection`).
REJECTION_FEATURES: Final = ("worst_word", "unexplained", "outside", "phones",
                              "frames_per_phone", "english_ratio", "english_overlap",
                              "english_total")
#: What ``score_weights`` may name: those, and the path ratio itself (a fitted curve
#: whose ratio coefficient is negative is written with it, ``asr_eval.fit_weights``).
WEIGHABLE: Final = ("phone_ratio", *REJECTION_FEATURES)

#: Intents that change what the robot does in the middle of a lesson: held to the
#: stricter thresholds (``strict_*``), as hard to fire by accident as ``freeze``.
STRICT_INTENTS: Final = ("start", "stop", "done", "cancel", "yes", "no", "freeze", "resume")


class SphinxSettings(BaseModel):
    """``speech_in: {adapter: pocketsphinx, …}`` (see :mod:`adapters.speech.sphinx`)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    adapter: Literal["pocketsphinx"] = "pocketsphinx"
    source: Literal["microphone", "stdin", "wav"] = "microphone"
    wav: str | None = None
    model_dir: str | None = Field(default=None, description="acoustic model (default: English)")
    dictionary: str | None = None
    lang: str = Field(default="en", description="language of the model (tag of utterances)")
    device: str | int | None = Field(default=None, description="sounddevice input device")
    realtime: bool = Field(default=True, description="wav source: play at real time")
    # rejection ---------------------------------------------------------------------
    # the confidence's curve and thresholds are chosen on the tuning part of the chatter
    # corpus by ``bench/asr.py --tune`` (docs/speech.md)
    min_confidence: float = Field(default=0.823756, ge=0.0, le=1.0)
    score_mid: float = Field(
        default=-75.793,
        description="acoustic log-likelihood ratio per speech frame, command grammar against "
        "the free phone loop, that means confidence 0.5 (with the other scores at 0)",
    )
    score_scale: float = Field(default=13.9028, gt=0.0, description="score units per logit")
    score_weights: dict[str, float] = Field(
        default_factory=lambda: {"worst_word": 0.06202, "phones": 0.15262,
                                 "frames_per_phone": -0.1001, "english_ratio": 0.01403,
                                 "english_overlap": 1.70028, "english_total": 0.12097},
        description="logits per unit of the other scores (worst_word, unexplained, outside, "
        "phones, frames_per_phone, english_ratio, english_overlap, english_total; "
        "phone_ratio itself) added to the confidence's (adapters/speech/sphinx/rejection.py)",
    )
    min_word_score: float = Field(
        default=-1e9,
        description="lowest log-likelihood ratio per frame of any single word against the "
        "phone loop over the same frames (a forced word in out-of-grammar speech); the "
        "confidence weighs it already",
    )
    max_unexplained: float = Field(
        default=0.02, ge=0.0, le=1.0,
        description="largest share of the loud speech explained as silence or noise after "
        "the first word (a gate before the confidence)",
    )
    max_outside: float = Field(
        default=0.02, ge=0.0, le=1.0,
        description="largest share of the loud speech before the first word or after the "
        "last (speech the grammar left out; a gate before the confidence)",
    )
    strict_intents: tuple[str, ...] = Field(
        default=STRICT_INTENTS,
        description="intents held to the strict_* thresholds (they change the lesson)",
    )
    strict_min_confidence: float = Field(default=0.881468, ge=0.0, le=1.0)
    strict_score_mid: float | None = Field(
        default=-140.408, description="the strict intents' own confidence curve (None: score_mid)")
    strict_score_scale: float | None = Field(default=46.435, gt=0.0)
    strict_score_weights: dict[str, float] | None = Field(
        default_factory=lambda: {"worst_word": 0.06684, "phones": 0.22455,
                                 "frames_per_phone": -0.07647, "english_ratio": 0.03421,
                                 "english_overlap": 1.78176, "english_total": 0.07166})
    strict_min_word_score: float = Field(default=-1e9)
    strict_max_unexplained: float = Field(default=0.02, ge=0.0, le=1.0)
    strict_max_outside: float = Field(default=0.02, ge=0.0, le=1.0)
    word_search: int = Field(
        default=1000, ge=0, le=200000,
        description="a third search over everyday English: the general language model "
        "restricted to its this many most frequent words and the grammar's, decoded "
        "alongside the grammar as a yardstick of the rejection (english_ratio, "
        "english_overlap); 0: off (then the fitted weights of those scores must be 0)",
    )
    general_lm: str | None = Field(
        default=None,
        description="n-gram language model of the word search (default: pocketsphinx's "
        "en-us.lm.bin; its words must be in the dictionary)",
    )
    # endpointing -------------------------------------------------------------------
    end_silence_s: float = Field(
        default=0.4, ge=0.03, le=2.0,
        description="silence that ends speech when no whole command was heard (yet)",
    )
    prefix_silence_s: float = Field(
        default=0.14, ge=0.02, le=2.0,
        description="silence that ends a whole command that a longer one continues "
        "(stop / stop the robot)",
    )
    command_silence_s: float = Field(
        default=0.1, ge=0.02, le=2.0,
        description="silence that ends a whole command that no longer one continues",
    )
    end_ratio: float = Field(
        default=0.9, gt=0.5, lt=1.0, description="share of the silence window that must be quiet"
    )
    energy_margin_db: float = Field(
        default=4.0, gt=0.0, le=40.0, description="a frame this far over the floor is speech"
    )
    onset_margin_db: float = Field(
        default=8.0, gt=0.0, le=40.0, description="speech opens this far over the floor"
    )
    noise_window_s: float = Field(
        default=2.0, ge=0.1, le=60.0, description="recent non-speech audio the floor is taken from"
    )
    preroll_s: float = Field(
        default=0.2, ge=0.0, le=1.0,
        description="audio before the detected onset also decoded (soft onsets such as s)",
    )
    max_utterance_s: float = Field(default=10.0, gt=0.5, le=60.0)
    # the robot's own voice -----------------------------------------------------------
    speaking_tail_s: float = Field(
        default=0.3, ge=0.0, le=10.0,
        description="after the robot stops speaking, audio opens no utterance for this long "
        "(its echo) but is kept: a child who starts at once is heard from the start",
    )
    max_speaking_s: float = Field(default=30.0, gt=0.0, le=600.0)
    # decoder -------------------------------------------------------------------------
    pronunciations: dict[str, str] = Field(default_factory=lambda: dict(DEFAULT_PRONUNCIATIONS))
    cmn: Literal["batch", "live"] = Field(
        default="live",
        description="live: decoded while spoken, with a running normalisation; batch: each "
        "utterance decoded at its end, normalised on itself (slower to answer)",
    )
    warmup_utterances: int = Field(
        default=3, ge=0, le=100,
        description="live: the first utterances are decoded as batch to seed the running "
        "normalisation (without it the first commands after start are often missed)",
    )
    dither: bool = Field(
        default=True,
        description="add 1/2 LSB of noise before the features (digital silence, as in "
        "synthesised files, otherwise derails the decoder); seeded, so results repeat",
    )
    decoder_options: dict[str, str | int | float | bool] = Field(
        default_factory=dict, description="extra pocketsphinx options, e.g. {beam: 1e-60}"
    )

    @field_validator("score_weights", "strict_score_weights")
    @classmethod
    def _known_features(cls, v: dict[str, float] | None) -> dict[str, float] | None:
        unknown = sorted(set(v or {}) - set(WEIGHABLE))
        if unknown:
            raise ValueError(f"unknown score_weights {unknown}; expected some of "
                             f"{', '.join(WEIGHABLE)}")
        return v
