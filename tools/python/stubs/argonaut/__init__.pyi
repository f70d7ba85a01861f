# Type stubs of the argonaut extension module (checked with mypy.stubtest in the tests).
from . import audio as audio
from . import direction as direction
from . import hearing as hearing
from . import motion as motion
from . import phonemes as phonemes

__version__: str
