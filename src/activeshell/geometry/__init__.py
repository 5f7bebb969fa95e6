"""Surface meshes: generation, import, symmetry planes, normals, curvature, measures."""

from activeshell.geometry.generate import eighth_sphere, ellipsoid, quarter_sphere, sphere
from activeshell.geometry.mesh import SurfaceMesh, from_linear, from_p2
from activeshell.geometry.meshfile import load_mesh
from activeshell.geometry.mirror import mirror
from activeshell.geometry.symmetry import SymmetryPlane

__all__ = ["SurfaceMesh", "SymmetryPlane", "eighth_sphere", "ellipsoid", "from_linear",
           "from_p2", "load_mesh", "mirror", "quarter_sphere", "sphere"]
