"""Private: every limit on the size of the work, in one place.

Plan and trajectory files (checked by :mod:`chainedform._file_checks`, documented in
:mod:`chainedform.io`) and animations (:func:`chainedform.vehicles.animate`, the
``--fps``/``--frames`` flags of ``chainedform vehicle``).
"""

from __future__ import annotations

__all__ = [
    "CONTIGUITY_RTOL",
    "MAX_COEFFICIENTS",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_FOURIER_TERMS",
    "MAX_FPS",
    "MAX_FRAMES",
    "MAX_MODEL_STATES",
    "MAX_SEGMENTS",
    "MIN_DURATION_SPACINGS",
]

#: Largest plan or trajectory file read, in bytes (64 MiB).
MAX_FILE_BYTES = 64 * 2**20
#: Deepest nesting of JSON arrays and objects (a plan file needs 5 levels).
MAX_DEPTH = 32
#: Most segments (phases) in one plan file.
MAX_SEGMENTS = 100_000
#: Most coefficients of one input of a polynomial segment.
MAX_COEFFICIENTS = 4096
#: Most coefficients of one series (``u1_cos``, ...) of a Fourier segment.
MAX_FOURIER_TERMS = 256
#: Most states ``order * length`` of a file's chained form.
MAX_MODEL_STATES = 1000
#: Consecutive segments are contiguous when the gap or overlap between them is at most this
#: fraction of the shorter one's duration (or a few float spacings of the switching time).
CONTIGUITY_RTOL = 1e-9
#: A segment must last at least this many float spacings of its end time (2**20: its time
#: is then resolved to about 1e-6 of its duration).
MIN_DURATION_SPACINGS = 2**20
#: Most frames of one animation (``frames``, or ``ceil(fps * duration) + 1``).
MAX_FRAMES = 10_000
#: Largest frame rate of the command line's animations, in frames per second.
MAX_FPS = 1000.0
