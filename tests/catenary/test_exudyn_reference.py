"""The single tensioned wire against Exudyn's ObjectANCFCable (an independent implementation of
the same gradient-deficient ANCF cable with |r'| - 1 axial strain). Skipped without exudyn
(``pip install exudyn``; the ``reference`` extra). In CI (``CI=true``, where ``.ci/run``
installs the extra) a missing exudyn fails the module instead."""

import os

import numpy as np
import pytest

from pantowind.catenary import natural_frequencies, single_wire_model, solve_static

if os.environ.get("CI") == "true":
    import exudyn as exu
else:
    exu = pytest.importorskip("exudyn", reason="exudyn not installed (optional reference code)")
pytestmark = pytest.mark.reference

L, MPL, EA, EI, N_EL, G = 55.0, 1.35, 1.8e7, 195.0, 40, 9.81


def _exudyn_wire(T, ends):
    from exudyn.itemInterface import (
        CoordinateConstraint,
        LoadForceVector,
        LoadMassProportional,
        MarkerBodyMass,
        MarkerNodeCoordinate,
        MarkerNodePosition,
        NodePointGround,
        NodePointSlope1,
        ObjectANCFCable,
    )

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    L0 = L / (1 + T / EA)
    nodes = [
        mbs.AddNode(NodePointSlope1(referenceCoordinates=[i * L / N_EL, 0, 0, 1 + T / EA, 0, 0]))
        for i in range(N_EL + 1)
    ]
    for i in range(N_EL):
        mbs.AddObject(
            ObjectANCFCable(
                nodeNumbers=[nodes[i], nodes[i + 1]],
                length=L0 / N_EL,
                massPerLength=MPL,
                bendingStiffness=EI,
                axialStiffness=EA,
            )
        )
    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0, 0, 0]))
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))

    def fix(node, comps):
        for c in comps:
            m = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
            mbs.AddObject(CoordinateConstraint(markerNumbers=[mg, m]))

    fix(nodes[0], [0, 1, 2])
    if ends == "fixed":
        fix(nodes[-1], [0, 1, 2])
    else:
        fix(nodes[-1], [1, 2])
        mp = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
        mbs.AddLoad(LoadForceVector(markerNumber=mp, loadVector=[T, 0, 0]))
    for i in range(N_EL):
        mb = mbs.AddMarker(MarkerBodyMass(bodyNumber=i))
        mbs.AddLoad(LoadMassProportional(markerNumber=mb, loadVector=[0, 0, -G]))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.staticSolver.newton.relativeTolerance = 1e-9
    ss.staticSolver.newton.absoluteTolerance = 1e-8
    ss.staticSolver.numberOfLoadSteps = 10
    ss.staticSolver.verboseMode = 0
    ss.solutionSettings.writeSolutionToFile = False  # no solution/ folder in the working tree
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    exu.SolveStatic(mbs, ss)
    z_mid = mbs.GetNodeOutput(nodes[N_EL // 2], exu.OutputVariableType.Position)[2]
    state = mbs.systemData.GetSystemState(exu.ConfigurationType.Current)
    mbs.systemData.SetSystemState(state, exu.ConfigurationType.Initial)
    freqs = exu.ComputeODE2Eigenvalues(mbs, convert2Frequencies=True)[0]
    return z_mid, np.sort(np.asarray(freqs))


@pytest.mark.parametrize("ends, tension", [("balance_weight", 22000.0), ("fixed", 10000.0)])
def test_single_wire_matches_exudyn(ends, tension):
    z_ref, f_ref = _exudyn_wire(tension, ends)
    model = single_wire_model(L, tension, MPL, EA, EI, 0.012, N_EL, ends=ends)
    q = solve_static(model)
    z = q[model.contact_wires[0].node_z_dofs[N_EL // 2]]
    assert z == pytest.approx(z_ref, rel=1e-6)
    f = natural_frequencies(model, q, 8)
    assert f == pytest.approx(f_ref[:8], rel=1e-6)
