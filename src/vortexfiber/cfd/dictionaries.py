"""The OpenFOAM dictionaries and initial fields of the nozzle case (:mod:`vortexfiber.cfd.case`).

Plain text writers: controlDict (with the sum(phi) function objects the runner reads),
fvSchemes, fvSolution (SIMPLEC), createPatchDict, the fields of ``0.orig`` with the boundary
conditions of docs/cfd.md, and the ``Allrun`` script.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from vortexfiber import __version__

if TYPE_CHECKING:
    from vortexfiber.cfd.case import CaseInfo

__all__ = [
    "FV_SCHEMES",
    "FV_SOLUTION",
    "OPEN_PATCHES",
    "PATCHES",
    "allrun",
    "control_dict",
    "create_patch_dict",
    "fields",
    "header",
    "vec",
]

#: Open boundaries of the case (totalPressure / pressureInletOutletVelocity).
OPEN_PATCHES = ("inlet", "exhaust", "yarnOutlet")
#: Patches whose flow rate the runner follows: the jets and the open boundaries.
PATCHES = ("jets", *OPEN_PATCHES)
#: Turbulence at the jets: intensity and mixing length over the jet diameter.
JET_INTENSITY = 0.05
JET_MIXING_LENGTH = 0.07
HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
  Written by vortexfiber {version}: {what}
\\*---------------------------------------------------------------------------*/
FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    object      {obj};
}}
"""


def vec(p: tuple[float, float, float] | list[float]) -> str:
    """An OpenFOAM vector ``(x y z)``."""
    return "(" + " ".join(f"{x:.9g}" for x in p) + ")"


def header(cls: str, obj: str, what: str) -> str:
    """The FoamFile header of a dictionary of class ``cls`` and object ``obj``."""
    return HEADER.format(version=__version__, what=what, cls=cls, obj=obj)


def create_patch_dict() -> str:
    return (
        header("dictionary", "createPatchDict", "the jets patch from the face set")
        + """
pointSync false;

patches
(
    {
        name jets;
        patchInfo
        {
            type patch;
        }
        constructFrom set;
        set jets;
    }
);
"""
    )


def control_dict(iterations: int) -> str:
    fos = []
    for p in PATCHES:
        fos.append(
            f"""    flow_{p}
    {{
        type            surfaceFieldValue;
        libs            ("libfieldFunctionObjects.so");
        regionType      patch;
        name            {p};
        operation       sum;
        fields          (phi);
        writeFields     false;
        log             true;
        writeControl    timeStep;
        writeInterval   1;
    }}"""
        )
    return (
        header("dictionary", "controlDict", "simpleFoam of the nozzle")
        + f"""
application     simpleFoam;
startFrom       latestTime;
startTime       0;
stopAt          endTime;
endTime         {iterations};
deltaT          1;
writeControl    timeStep;
writeInterval   {iterations};
purgeWrite      0;
writeFormat     ascii;
writePrecision  8;
writeCompression off;
timeFormat      general;
timePrecision   8;
runTimeModifiable true;

functions
{{
"""
        + "\n".join(fos)
        + "\n}\n"
    )


FV_SCHEMES = """
ddtSchemes
{
    default         steadyState;
}

gradSchemes
{
    default         cellLimited Gauss linear 1;
}

divSchemes
{
    default         none;
    div(phi,U)      bounded Gauss linearUpwind grad(U);
    div(phi,k)      bounded Gauss upwind;
    div(phi,omega)  bounded Gauss upwind;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}

laplacianSchemes
{
    default         Gauss linear limited corrected 0.33;
}

interpolationSchemes
{
    default         linear;
}

snGradSchemes
{
    default         limited corrected 0.33;
}

wallDist
{
    method          meshWave;
}
"""

FV_SOLUTION = """
solvers
{
    p
    {
        solver          GAMG;
        smoother        GaussSeidel;
        tolerance       1e-7;
        relTol          0.05;
    }

    "(U|k|omega)"
    {
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0.1;
    }
}

SIMPLE
{
    nNonOrthogonalCorrectors 0;
    consistent      yes;
}

relaxationFactors
{
    equations
    {
        U               0.7;
        "(k|omega)"     0.5;
    }
}
"""


def field_dict(cls: str, name: str, dims: str, internal: str, patches: dict[str, str]) -> str:
    body = "\n".join(f"    {p}\n    {{\n{v}\n    }}" for p, v in patches.items())
    return (
        header(cls, name, "initial and boundary conditions")
        + f"\ndimensions      {dims};\n\ninternalField   {internal};\n\nboundaryField\n{{\n"
        + body
        + "\n}\n"
    )


def fields(info: CaseInfo) -> dict[str, str]:
    walls = ("casing", "spindle")
    k_amb, om_amb = 1e-2, 1e3

    def ind(text: str) -> str:
        return "\n".join("        " + t for t in text.strip().splitlines())

    u = {p: ind("type pressureInletOutletVelocity;\nvalue uniform (0 0 0);") for p in OPEN_PATCHES}
    u["jets"] = ind(
        f"""type cylindricalInletVelocity;
origin (0 0 0);
axis (0 0 1);
axialVelocity constant {info.jet_axial_velocity:.9g};
radialVelocity constant {info.jet_radial_velocity:.9g};
rpm constant {info.rpm:.9g};
value uniform (0 0 0);"""
    )
    u.update({w: ind("type noSlip;") for w in walls})
    p = {o: ind("type totalPressure;\np0 uniform 0;\nvalue uniform 0;") for o in OPEN_PATCHES}
    p.update({w: ind("type zeroGradient;") for w in ("jets", *walls)})
    k = {o: ind(f"type inletOutlet;\ninletValue uniform {k_amb};\nvalue uniform {k_amb};")
         for o in OPEN_PATCHES}  # fmt: skip
    k["jets"] = ind(
        f"type turbulentIntensityKineticEnergyInlet;\nintensity {JET_INTENSITY};\nvalue uniform 1;"
    )
    k.update({w: ind("type kqRWallFunction;\nvalue uniform 1;") for w in walls})
    om = {o: ind(f"type inletOutlet;\ninletValue uniform {om_amb};\nvalue uniform {om_amb};")
          for o in OPEN_PATCHES}  # fmt: skip
    om["jets"] = ind(
        "type turbulentMixingLengthFrequencyInlet;\n"
        f"mixingLength {JET_MIXING_LENGTH * info.jet_diameter:.6g};\nvalue uniform 1e4;"
    )
    om.update({w: ind("type omegaWallFunction;\nvalue uniform 1e4;") for w in walls})
    nut = {o: ind("type calculated;\nvalue uniform 0;") for o in (*OPEN_PATCHES, "jets")}
    nut.update({w: ind("type nutkWallFunction;\nvalue uniform 0;") for w in walls})
    return {
        "U": field_dict("volVectorField", "U", "[0 1 -1 0 0 0 0]", "uniform (0 0 0)", u),
        "p": field_dict("volScalarField", "p", "[0 2 -2 0 0 0 0]", "uniform 0", p),
        "k": field_dict("volScalarField", "k", "[0 2 -2 0 0 0 0]", "uniform 1", k),
        "omega": field_dict("volScalarField", "omega", "[0 0 -1 0 0 0 0]", "uniform 1e4", om),
        "nut": field_dict("volScalarField", "nut", "[0 2 -1 0 0 0 0]", "uniform 0", nut),
    }


def allrun() -> str:
    return """#!/bin/sh
# The steps of 'vortexfiber cfd run' (serial). Debian's OpenFOAM needs only WM_PROJECT_DIR.
cd "${0%/*}" || exit 1
export WM_PROJECT_DIR="${WM_PROJECT_DIR:-/usr/share/openfoam}"
set -e
blockMesh > log.blockMesh 2>&1
topoSet > log.topoSet 2>&1
createPatch -overwrite > log.createPatch 2>&1
rm -rf 0 && cp -r 0.orig 0
checkMesh > log.checkMesh 2>&1
simpleFoam > log.simpleFoam 2>&1
"""
