"""Direct3D 9 shader bytecode both ways: IR → DWORDs (``writer``), DWORDs → IR (``reader``),
the CTAB constant table (``ctab``) and the files bytecode comes in (``containers``)."""
from .reader import Decoded, decode, dwords_from_bytes
from .writer import encode_program, to_bytes

__all__ = ["Decoded", "decode", "dwords_from_bytes", "encode_program", "to_bytes"]
