"""`import voxx` from /usr/bin/python3 exposes every public class at top level."""
import sys

import voxx
from voxx import (vtkVoxxChannelTransferFunctions, vtkVoxxCMapSegmenter, vtkVoxxPhantomSource,
                  vtkVoxxRegionSelector, vtkVoxxTIFFStackReader)

for cls in (vtkVoxxTIFFStackReader, vtkVoxxPhantomSource, vtkVoxxChannelTransferFunctions,
            vtkVoxxCMapSegmenter, vtkVoxxRegionSelector):
    obj = cls()
    assert obj.GetClassName() == cls.__name__, obj.GetClassName()
    assert hasattr(voxx, cls.__name__)
r = vtkVoxxTIFFStackReader()
r.SetResampleFactors(2, 2, 1)
assert r.GetResampleFactors() == (2, 2, 1)
r.SetChannelEnabled(1, False)
assert not r.GetChannelEnabled(1) and r.GetChannelEnabled(0)
print("voxx", voxx.__version__, "from", voxx.__file__, "python", sys.executable)
