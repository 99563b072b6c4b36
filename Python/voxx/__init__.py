"""Voxx: microscopy volume rendering and 3D segmentation for VTK and ParaView.

Every public class of the Voxx VTK modules is available at top level::

    from voxx import vtkVoxxTIFFStackReader
"""
# ParaView's VTK must be importable first: our wrapped modules depend on it.
import vtkmodules.vtkCommonCore  # noqa: F401
import vtkmodules.vtkCommonExecutionModel  # noqa: F401

from .VoxxIO import *  # noqa: F401,F403
from .VoxxFilters import *  # noqa: F401,F403
from .VoxxRendering import *  # noqa: F401,F403

__version__ = "0.1.0"
