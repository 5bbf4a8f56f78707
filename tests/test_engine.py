"""Closed loop: the paper scenario against the paper's claims and the theory's invariants.

The paper scenario is deterministic, so its results are pinned exactly: every count, and the
continuous figures to ``PIN_RTOL``. Why that tolerance: the same run with the observer's
signed powers evaluated another way (``|a|**p sgn(a)`` instead of ``exp(p log|a|)``, a pure
reordering of the floating-point work) fires on exactly the same steps and moves the tail RMS
values by at most 2e-13 relative; the closest trigger decision of the 300 s run is 6.4e-6
(relative) away from its threshold, and the closest branch decision 1.1e-3, so no rounding
change flips a count. A real change moves them far more: raising c2 by 1 % (2 -> 2.02)
already changes the counts of the first 20 s, and so does a 20-30 % change of any other gain
or threshold of config/paper.yaml (b1, c1, b2, c2, alpha, delta, ell, chi, s1, s2, gamma).
1e-6 sits far from both. A new numerical core (e.g. compiled kernels) must reproduce these numbers;
if a deliberate change of the model or the scheme moves them, re-measure and say so in the
commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config import load_config
from auv_formation.counting import paper_table1
from auv_formation.engine import simulate
from auv_formation.metrics import run_metrics, summary_dict
from auv_formation.scenario import build_scenario
from plant_sim.model import kinematics_inverse
from tests.conftest import PAPER, ROOT, paper_config, paper_run

PIN_RTOL = 1e-6
#: for the few pinned values near zero (final pitch, rad): the round-off floor of a 6000-step
#: run across CPUs. On an AMD EPYC (AVX2, 2026-12-17) every survey count equalled its pin
#: and the one deviation was 5.6e-12 rad on a 1.9e-6 rad pitch (1e-12 had been the pinning
#: machine's own floor)
PIN_ATOL = 1e-10

#: ``auv-formation simulate config/paper.yaml`` (300 s, dt = 0.01 s), per follower
PAPER_PINS = {
    "auv1": dict(
        channel_updates=[5977, 6025, 5098, 8537, 5767], wrench_messages=19690,
        tail_rms_e1=[0.002581721514, 0.002733049787, 0.002002940729, 0.004158438277,
                     0.000469284724],
        min_margin_e1=[1.4, 1.5, 1.6, 1.9, 1.85],
        min_margin_e2=[1.167739037, 0.9631076856, 1.209258713, 1.763047367, 1.678926248],
        observer_tail_rms_v=[0.009585677615, 0.009585027386, 0.009588137053, 0.009575225098,
                             0.01104540936],
        final_eta=[-5.593343226, -2.202281973, 14.99615036, 0.00363014698, 6.00024675]),
    "auv2": dict(
        channel_updates=[6252, 5827, 5262, 8974, 5097], wrench_messages=21258,
        tail_rms_e1=[0.00319472053, 0.00340295912, 0.002526916938, 0.004396371721,
                     0.0003253626434],
        min_margin_e1=[0.7, 0.7, 0.7993686347, 0.95, 0.9496325046],
        min_margin_e2=[0.7838695183, 0.3838695183, 0.5296293567, 0.8815236835, 0.8615236835],
        observer_tail_rms_v=[0.009584434177, 0.009583923893, 0.009589839326, 0.01101151956,
                             0.0096028431],
        final_eta=[-5.594703204, 3.797905401, 14.99534306, 0.003605610032, 6.000227305]),
}
#: the same with ``--trigger time`` (time-triggered, the nominal law (23) every step)
TTM_PINS = {
    "auv1": dict(
        channel_updates=[30000] * 5, wrench_messages=30000,
        tail_rms_e1=[0.0002368907485, 0.0002367644084, 0.0002373955804, 0.000236392436,
                     0.0001776213004],
        min_margin_e1=[1.4, 1.5, 1.6, 1.9, 1.85],
        min_margin_e2=[1.167739037, 0.9631076856, 1.209258713, 1.763047367, 1.678926248],
        observer_tail_rms_v=[0.006407295936, 0.006405273641, 0.006433053424, 0.006406321544,
                             0.005322680497],
        final_eta=[-5.588434178, -2.20349723, 14.99970082, 0.000254907907, 6.000135859]),
    "auv2": dict(
        channel_updates=[30000] * 5, wrench_messages=30000,
        tail_rms_e1=[0.0002355271564, 0.0001767067836, 0.0002336274804, 0.0001751619776,
                     0.0002351814284],
        min_margin_e1=[0.7, 0.7, 0.7992403956, 0.95, 0.9496228537],
        min_margin_e2=[0.7838695183, 0.3838695183, 0.5296293567, 0.8815236835, 0.8615236835],
        observer_tail_rms_v=[0.006440199264, 0.005333369309, 0.006398587829, 0.00530398947,
                             0.006441317166],
        final_eta=[-5.58850153, 3.796341072, 14.99966821, 6.209910377e-05, 5.999690805]),
}
#: the first 20 s of the paper scenario (cheap: the mutation run uses these)
SHORT_PINS = {
    "auv1": dict(
        channel_updates=[666, 419, 469, 650, 593], wrench_messages=1377,
        tail_rms_e1=[0.00474322203, 0.00080101831, 0.001075843606, 0.00522673641,
                     6.894342822e-05],
        min_margin_e1=[1.4, 1.5, 1.6, 1.9, 1.85],
        min_margin_e2=[1.167739037, 0.9631076856, 1.209258713, 1.763047367, 1.678926248],
        observer_tail_rms_v=[0.009561689435, 0.009599190024, 0.00959751087, 0.009565809335,
                             0.0110577968],
        final_eta=[7.781970294, -1.422751867, 0.9989433076, 0.00520164349, 0.4001008461]),
    "auv2": dict(
        channel_updates=[656, 411, 406, 692, 386], wrench_messages=1560,
        tail_rms_e1=[0.00586058657, 0.0008601129775, 0.001139392979, 0.00625502951,
                     0.0002301310148],
        min_margin_e1=[0.7, 0.7, 0.7993686347, 0.95, 0.9496325046],
        min_margin_e2=[0.7838695183, 0.3838695183, 0.5296293567, 0.8815236835, 0.8615236835],
        observer_tail_rms_v=[0.009560497724, 0.009602619012, 0.009596846139, 0.01096962264,
                             0.009601524453],
        final_eta=[7.780730064, 4.577166518, 0.9988904978, 0.006199207661, 0.400172577]),
}
SHORT_TTM_PINS = {
    "auv1": dict(
        channel_updates=[2000] * 5, wrench_messages=2000,
        tail_rms_e1=[0.0002362995011, 0.0002370347548, 0.0002375138133, 0.000236354628,
                     0.000177848598],
        observer_tail_rms_v=[0.006405436829, 0.006405975183, 0.006429740172, 0.006407014653,
                             0.005328862102],
        final_eta=[7.788690709, -1.421548792, 0.999899049, -0.000248658093, 0.4001415702]),
    "auv2": dict(
        channel_updates=[2000] * 5, wrench_messages=2000,
        tail_rms_e1=[0.0002342272203, 0.0001770775325, 0.0002336534894, 0.0001752559912,
                     0.0002331568447],
        observer_tail_rms_v=[0.006412538054, 0.005329353231, 0.006393579973, 0.00530773028,
                             0.006382527849],
        final_eta=[7.788101073, 4.578518466, 1.000081136, 6.047966666e-05, 0.4001671977]),
}


#: the first 5 s of the variants of the paper scenario (other code paths, cheap)
VARIANT_PINS = {
    "transport.mode=channels": {
        "auv1": dict(
            channel_updates=[259, 210, 200, 186, 173], wrench_messages=419,
            tail_rms_e1=[0.004749702139, 0.0007552149789, 0.001901510462, 0.00481044567,
                         0.0002865708445],
            observer_tail_rms_v=[0.009513767677, 0.009635560546, 0.009600834874,
                                 0.009531594338, 0.01100723752],
            final_eta=[1.993184232, -2.899928597, 0.2481928282, 0.006201371716, 0.09990863732]),
        "auv2": dict(
            channel_updates=[229, 183, 165, 157, 127], wrench_messages=415,
            tail_rms_e1=[0.004503717369, 0.002188666018, 0.002786467482, 0.006380986066,
                         0.0006227145805],
            observer_tail_rms_v=[0.009579807631, 0.009639799465, 0.009555719202,
                                 0.01102556138, 0.009618037152],
            final_eta=[1.991508141, 3.09928542, 0.2483100088, 0.006354223342, 0.1001925657]),
    },
    "controller.vd_dot=backward": {
        "auv1": dict(
            channel_updates=[260, 200, 212, 191, 143], wrench_messages=400,
            tail_rms_e1=[0.005170165027, 0.002334294145, 0.002886650068, 0.005289195716,
                         0.0007011472323],
            observer_tail_rms_v=[0.009513410734, 0.008292790455, 0.009549724219,
                                 0.00960848563, 0.01102468866],
            final_eta=[1.993210176, -2.899706431, 0.2481313933, 0.006033091966, 0.09983745647]),
        "auv2": dict(
            channel_updates=[218, 184, 165, 143, 126], wrench_messages=398,
            tail_rms_e1=[0.004274056184, 0.002478096239, 0.002706999597, 0.006353554065,
                         0.0009267879131],
            observer_tail_rms_v=[0.009584122741, 0.009600558706, 0.01103198134,
                                 0.01102235175, 0.01100088988],
            final_eta=[1.992020781, 3.09933835, 0.2481235918, 0.006252014834, 0.1000722397]),
    },
    "observer.kind=fdo": {
        "auv1": dict(
            channel_updates=[317, 188, 224, 222, 122], wrench_messages=431,
            tail_rms_e1=[0.008514176341, 0.002747347232, 0.005191675499, 0.009623285071,
                         0.001666046804],
            observer_tail_rms_v=[0.0009200687298, 0.001190705814, 0.0009889263402,
                                 0.0008964422069, 0.001390117033],
            final_eta=[1.990308537, -2.900990459, 0.2458630813, 0.009000170699, 0.09816401013]),
        "auv2": dict(
            channel_updates=[287, 156, 166, 130, 82], wrench_messages=362,
            tail_rms_e1=[0.009962243903, 0.002961610289, 0.006281371622, 0.01061636889,
                         0.002162805968],
            observer_tail_rms_v=[0.0009225774281, 0.001289193265, 0.0009920978802,
                                 0.0009077901411, 0.001389792332],
            final_eta=[1.988923169, 3.100378104, 0.2448710284, 0.01074642518, 0.1016260484]),
    },
    "observer.kind=ftdo": {
        "auv1": dict(
            channel_updates=[317, 185, 204, 222, 121], wrench_messages=428,
            tail_rms_e1=[0.008511823519, 0.002798992502, 0.004931679507, 0.009640526942,
                         0.001560818395],
            observer_tail_rms_v=[0.0009189556132, 0.001197312994, 0.0009891493554,
                                 0.0008952286966, 0.00138753006],
            final_eta=[1.990309849, -2.901644809, 0.2472174315, 0.009084352761, 0.0982502538]),
        "auv2": dict(
            channel_updates=[287, 154, 161, 134, 82], wrench_messages=405,
            tail_rms_e1=[0.009961522625, 0.002962945302, 0.006276766398, 0.01062454572,
                         0.002162346831],
            observer_tail_rms_v=[0.0009214763941, 0.001287985113, 0.00099171863,
                                 0.000909513485, 0.001388922638],
            final_eta=[1.988924802, 3.100355795, 0.2448904247, 0.01075887844, 0.1016333287]),
    },
}


#: The presets beyond the paper (docs/choices.md, "Beyond the paper"), pinned as the paper's
#: scenario is: a change of the preset (issue 19: trigger.tolerance 0.0005 -> 0.001 gave
#: 1408 / 1306 messages, controller.hold 0.1 -> 0.05 1881 / 1881, and no test failed) or of
#: the core moves them. One decision per wrench: every channel counts every message.
#: Unlike the paper scenario's, these results can depend on the last bits of the arithmetic:
#: with the previous preset (issue 19) the same source run without the JIT sent a few
#: messages more or fewer (survey: 1557 / 1378 against the compiled 1558 / 1379), so they are
#: the pins of this compiled core on this machine; re-measure them (``python -m
#: auv_formation.headline`` prints the headline figures) where the build differs.
#: ``auv-formation simulate config/efficient.yaml`` (300 s, dt = 0.01 s), per follower
EFFICIENT_PINS = {
    "auv1": dict(
        channel_updates=[1014] * 5, wrench_messages=1014,
        tail_rms_e1=[1.847803012e-05, 1.918348548e-05, 6.722085112e-06, 2.23407674e-06,
            7.32741157e-06],
        min_margin_e1=[1.4, 1.5, 1.6, 1.9, 1.85],
        min_margin_e2=[1.32133474, 1.101186638, 1.329897944, 1.812961575, 1.743799835],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-5.58834019, -2.203397374, 15.00000262, 1.237840751e-06, 5.999996649]),
    "auv2": dict(
        channel_updates=[975] * 5, wrench_messages=975,
        tail_rms_e1=[1.677371071e-05, 1.736695394e-05, 7.255768784e-06, 2.873302918e-06,
            7.24997173e-06],
        min_margin_e1=[0.7, 0.7, 0.7989869759, 0.95, 0.9494410447],
        min_margin_e2=[0.8606673702, 0.4606673702, 0.5899489721, 0.9064807874, 0.8864807874],
        min_inter_event_s=[0.02, 0.02, 0.02, 0.02, 0.02],
        final_eta=[-5.588295767, 3.796590858, 14.9999918, -2.538324305e-06, 6.00001043]),
}
#: its first 20 s (cheap: the mutation run uses these)
SHORT_EFFICIENT_PINS = {
    "auv1": dict(
        channel_updates=[115] * 5, wrench_messages=115,
        tail_rms_e1=[2.322776896e-05, 1.461427659e-05, 4.946604228e-06, 6.067980473e-06,
            7.269617349e-06],
        min_margin_e1=[1.4, 1.5, 1.6, 1.9, 1.85],
        min_margin_e2=[1.32133474, 1.101186638, 1.329897944, 1.812961575, 1.743799835],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[7.788387422, -1.421206577, 0.9999890103, 6.790093083e-07, 0.3999858612]),
    "auv2": dict(
        channel_updates=[101] * 5, wrench_messages=101,
        tail_rms_e1=[2.101785651e-05, 1.370176943e-05, 5.07821891e-06, 7.258310535e-06,
            6.698015131e-06],
        min_margin_e1=[0.7, 0.7, 0.7989869759, 0.95, 0.9494410447],
        min_margin_e2=[0.8606673702, 0.4606673702, 0.5899489721, 0.9064807874, 0.8864807874],
        min_inter_event_s=[0.02, 0.02, 0.02, 0.02, 0.02],
        final_eta=[7.788397675, 4.578800293, 0.9999853467, 3.384486775e-06, 0.3999822038]),
}
#: ``config/survey.yaml`` (4 followers, serpentine leader), 300 s
SURVEY_PINS = {
    "auv1": dict(
        channel_updates=[1024] * 5, wrench_messages=1024,
        tail_rms_e1=[2.200213785e-05, 1.416292613e-05, 6.985718345e-06, 3.633075157e-06,
            4.020081783e-06],
        min_margin_e1=[0.6, 0.9792939466, 0.5, 0.2, 0.15],
        min_margin_e2=[0.8540518102, 0.7005270371, 0.3531893608, 0.2372757443, 0.1416139573],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[154.0000312, 5.202274629, -0.838258292, 3.047989505e-06, -0.5460944423]),
    "auv2": dict(
        channel_updates=[1002] * 5, wrench_messages=1002,
        tail_rms_e1=[1.993738016e-05, 1.243624277e-05, 7.552024468e-06, 3.992967698e-06,
            4.208943528e-06],
        min_margin_e1=[0.4621100668, 0.3, 0.2991116057, 0.15, 0.1],
        min_margin_e2=[0.4595957502, 0.6832279147, 0.3959136165, 0.2279568082, 0.1315139208],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[150.0000186, 1.202285018, -0.8382572012, 1.932834179e-06, -0.5460973991]),
    "auv3": dict(
        channel_updates=[1064] * 5, wrench_messages=1064,
        tail_rms_e1=[2.469876305e-05, 1.404095554e-05, 7.06883724e-06, 3.927881881e-06,
            7.107283592e-06],
        min_margin_e1=[1.5, 1.8, 1.799711673, 2.7, 2.5],
        min_margin_e2=[0.7795680825, 1.236132838, 0.776132838, 2.452566418, 2.09778102],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[149.9999974, 9.202302099, -0.8382511705, 6.304974683e-07, -0.5460946841]),
    "auv4": dict(
        channel_updates=[986] * 5, wrench_messages=986,
        tail_rms_e1=[1.859543068e-05, 1.264441723e-05, 8.644220188e-06, 4.871945325e-06,
            4.917843211e-06],
        min_margin_e1=[0.2, 0.17794973, 0.3, 0.1, 0.1],
        min_margin_e2=[0.8833789353, 0.2513506034, 0.699355473, 0.2186378722, 0.2186378722],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[146.0000125, 5.202288091, -0.8382600002, -4.687941304e-06, -0.5460926562]),
}
#: ``config/fast_circle.yaml`` (5 followers, 0.6 m/s circle), 300 s
FAST_CIRCLE_PINS = {
    "auv1": dict(
        channel_updates=[953] * 5, wrench_messages=953,
        tail_rms_e1=[1.594032062e-05, 1.633031389e-05, 1.301025967e-05, 8.328741131e-06,
            8.865443858e-06],
        min_margin_e1=[0.4, 0.4, 0.5, 0.55, 0.5],
        min_margin_e2=[1.259789185, 1.140210815, 1.319556204, 1.40825665, 1.359556204],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-8.048623896, -3.657791528, 2.7739453e-07, 1.712746849e-07, 11.99999947]),
    "auv2": dict(
        channel_updates=[997] * 5, wrench_messages=997,
        tail_rms_e1=[1.704799423e-05, 1.75752586e-05, 1.151491947e-05, 5.440347984e-06,
            6.093995684e-06],
        min_margin_e1=[0.5542614435, 0.7, 0.7, 0.4, 0.2993918613],
        min_margin_e2=[0.178710946, 0.9606673702, 0.9606673702, 0.6199744861, 0.399355473],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-8.04860039, -0.6578083246, -2.503350826e-06, -4.698890578e-06, 11.99999666]),
    "auv3": dict(
        channel_updates=[1010] * 5, wrench_messages=1010,
        tail_rms_e1=[1.87184961e-05, 1.935736781e-05, 1.079340058e-05, 6.479668313e-06,
            8.195495319e-06],
        min_margin_e1=[1.2, 1.4, 1.5, 1.8, 1.7],
        min_margin_e2=[1.157421892, 0.9213347405, 1.101186638, 1.635044278, 1.497712029],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-8.048565383, 5.342161499, -3.67650886e-07, -1.385976778e-05, 11.99998939]),
    "auv4": dict(
        channel_updates=[932] * 5, wrench_messages=932,
        tail_rms_e1=[1.484231676e-05, 1.557568486e-05, 1.429738438e-05, 7.593881185e-06,
            6.78885445e-06],
        min_margin_e1=[0.3, 0.3, 0.3, 0.2, 0.1981504404],
        min_margin_e2=[0.7797626724, 1.020237328, 1.020237328, 0.409987243, 0.369987243],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-8.04859865, 8.342189911, -4.004544031e-06, -6.802670903e-06, 11.99999521]),
    "auv5": dict(
        channel_updates=[1049] * 5, wrench_messages=1049,
        tail_rms_e1=[2.084148124e-05, 2.147711037e-05, 1.037686113e-05, 6.056703259e-06,
            8.235976562e-06],
        min_margin_e1=[2.5, 2.8, 2.8, 3.7, 3.4],
        min_margin_e2=[0.8979787509, 0.8426694809, 0.8426694809, 2.44759967, 1.955424057],
        min_inter_event_s=[0.01, 0.01, 0.01, 0.01, 0.01],
        final_eta=[-3.048593759, 2.342185473, -1.999999497, -5.812536694e-06, 11.999996]),
}


def _check_pins(r, pins: dict[str, dict]) -> None:
    """Counts exactly, continuous figures to PIN_RTOL (the printed pins carry 10 digits)."""
    assert r.steps_done == r.steps and r.stop_reason is None and r.violations == []
    # a wrench message goes out exactly at the steps where some channel fired
    np.testing.assert_array_equal(r.sent, r.fired.any(axis=-1))
    ms = {m.name: m for m in run_metrics(r)}
    assert list(ms) == list(pins)
    for i, (name, want) in enumerate(pins.items()):
        m = ms[name]
        for key, value in want.items():
            got = r.eta[-1, i] if key == "final_eta" else getattr(m, key)
            if key in ("channel_updates", "wrench_messages"):
                assert got == value, (name, key, got)
            else:
                np.testing.assert_allclose(got, value, rtol=max(PIN_RTOL, 5e-10),
                                           atol=PIN_ATOL, err_msg=f"{name} {key}")


@pytest.fixture(scope="module")
def paper_metrics():
    r = paper_run()
    return r, run_metrics(r)


@pytest.mark.slow
def test_paper_scenario_results_are_pinned(paper_metrics) -> None:
    r, _ = paper_metrics
    _check_pins(r, PAPER_PINS)


@pytest.mark.slow
def test_time_triggered_paper_run_is_pinned() -> None:
    _check_pins(paper_run("trigger.mode=time"), TTM_PINS)


def test_first_20_s_of_the_paper_scenario_are_pinned() -> None:
    _check_pins(paper_run("simulation.duration=20.0"), SHORT_PINS)


def test_first_20_s_time_triggered_are_pinned() -> None:
    _check_pins(paper_run("simulation.duration=20.0", "trigger.mode=time"), SHORT_TTM_PINS)


def _preset(name: str, *overrides: str):
    return simulate(load_config(ROOT / "config" / f"{name}.yaml", list(overrides)),
                    progress=False)


@pytest.mark.slow
def test_efficient_preset_results_are_pinned() -> None:
    _check_pins(_preset("efficient"), EFFICIENT_PINS)


def test_first_20_s_of_the_efficient_preset_are_pinned() -> None:
    """The preset's results may depend on the last bits of the arithmetic (the previous
    preset's plain-Python run sent 116 / 109 messages in these 20 s against the compiled
    116 / 108). The current design's plain-Python run (NUMBA_DISABLE_JIT=1) sends the
    compiled 115 / 101 and its continuous figures differ by at most 6e-7 relative, inside
    PIN_RTOL, so these pins hold for both (measured when they were set)."""
    _check_pins(_preset("efficient", "simulation.duration=20.0"), SHORT_EFFICIENT_PINS)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "pins"), [("survey", "SURVEY_PINS"),
                                            ("fast_circle", "FAST_CIRCLE_PINS")])
def test_survey_and_fast_circle_results_are_pinned(name: str, pins: str) -> None:
    _check_pins(_preset(name), globals()[pins])


@pytest.mark.parametrize("variant", list(VARIANT_PINS))
def test_first_5_s_of_the_variants_are_pinned(variant: str) -> None:
    r = paper_run("simulation.duration=5.0", variant)
    _check_pins(r, VARIANT_PINS[variant])
    if variant == "transport.mode=channels":
        # the plant holds u_eq; the body wrench it applies at t_k is M R(eta_k)^-1 u_eq
        sc = build_scenario(paper_config("simulation.duration=5.0", variant))
        np.testing.assert_allclose(
            r.signals["tau"], sc.params.mass_diag * kinematics_inverse(r.eta[:-1],
                                                                     r.signals["u_eq"]),
            rtol=1e-12, atol=1e-9)


def test_first_decision_fires_every_channel_even_with_nothing_to_correct() -> None:
    """Algorithm A1 sends at t0 whatever the thresholds say; afterwards the rule decides. At a
    state with e1 = e2 = 0 and the drift equal to x0_ddot the law gives u_bar = 0, so the
    candidate equals the held value 0 and only the first step may fire."""
    from auv_formation.event_controller import control_step, initial_hold

    for transport in ("wrench", "channels"):
        sc = build_scenario(paper_config(f"transport.mode={transport}",
                                         "simulation.duration=1.0"))
        ref = sc.references()
        x0, x0_dot, x0_ddot = ref.x0[0], ref.x0_dot[0], ref.x0_ddot[0]
        x = np.broadcast_to(x0, (sc.n, 5)) - sc.offsets
        v_hat = np.broadcast_to(x0_dot, (sc.n, 5)).copy()
        drift = np.broadcast_to(x0_ddot, (sc.n, 5)).copy()
        hold = initial_hold(sc.n)
        assert hold.step == 0
        np.testing.assert_array_equal(hold.tau, 0.0)
        np.testing.assert_array_equal(hold.u_eq, 0.0)
        first = control_step(sc, hold, x, x0, x0_dot, x0_ddot, v_hat, drift)
        np.testing.assert_allclose(first.control.u_bar, 0.0, atol=1e-12)
        assert first.decision.fired.all() and first.send.all(), transport
        assert first.state.step == 1
        # what is remembered is what was sent: the applied input and its body wrench
        np.testing.assert_array_equal(first.state.u_eq, first.applied)
        np.testing.assert_allclose(
            first.state.tau, sc.params.mass_diag * kinematics_inverse(x, first.applied),
            rtol=1e-12, atol=1e-12)
        second = control_step(sc, first.state, x, x0, x0_dot, x0_ddot, v_hat, drift)
        assert not second.decision.fired.any() and not second.send.any(), transport
        assert second.state.step == 2
        np.testing.assert_allclose(second.applied, 0.0, atol=1e-12)


@pytest.mark.slow
def test_paper_scenario_completes_without_constraint_violation(paper_metrics) -> None:
    r, ms = paper_metrics
    assert r.steps_done == 30000 and r.stop_reason is None
    assert r.violations == []
    for m in ms:
        assert m.constraint_violations == 0
        assert max(m.max_abs_e1_over_kappa) < 1 and max(m.max_abs_e2_over_kappa) < 1
        assert min(m.min_margin_e1) > 0 and min(m.min_margin_e2) > 0
    assert np.isfinite(r.eta).all() and np.isfinite(r.signals["u_eq"]).all()


@pytest.mark.slow
def test_paper_tail_error_is_inside_the_one_percent_band(paper_metrics) -> None:
    """The paper's claim (Figs. 2-6): e1 inside 1 % of kappa1 in steady state."""
    r, ms = paper_metrics
    for i, m in enumerate(ms):
        band = 0.01 * r.kappa1[i]
        assert np.all(np.asarray(m.tail_rms_e1) < band), (m.name, m.tail_rms_e1)


def _table1_reductions() -> list[float]:
    doc = paper_table1()
    tt = doc["time_triggered_updates_per_channel"]
    return [100.0 * (1.0 - u / tt) for f in doc["followers"].values()
            for u in f["channel_updates"]]


@pytest.mark.slow
def test_paper_update_reduction_against_table1(paper_metrics) -> None:
    """The band is the claim here: Table 1's per-channel savings span 72.9-82.4 % (mean
    78.3 %). Ours span 70.1-83.0 % (mean 79.1 %): the mean is inside the paper's band and
    within 1 point of the paper's mean; every channel is inside it except both pitch
    channels (71.5 %, 70.1 %, up to 2.8 points below) and one yaw and one z channel (83.0 %,
    0.6 points above). The paper does not publish its leader path, offsets, initial state
    or s1, s2, chi (docs/choices.md), so its exact counts cannot be reproduced; the exact
    counts of *our* scenario are pinned above."""
    paper = _table1_reductions()
    lo, hi = min(paper), max(paper)
    assert (round(lo, 1), round(hi, 1)) == (72.9, 82.4)
    _, ms = paper_metrics
    ours = [red for m in ms for red in m.reduction_pct]
    assert lo <= float(np.mean(ours)) <= hi
    assert abs(float(np.mean(ours)) - float(np.mean(paper))) < 1.0
    outside = {(m.name, j): red for m in ms for j, red in enumerate(m.reduction_pct)
               if not lo <= red <= hi}
    assert all(lo - 3.0 < red < hi + 1.0 for red in outside.values()), outside
    assert sorted(k for k, red in outside.items() if red < lo) == [("auv1", 3), ("auv2", 3)]
    for m in ms:
        # a wrench carries all five channels: it is sent more often than any one channel
        assert max(m.channel_updates) <= m.wrench_messages <= sum(m.channel_updates)


def test_no_zeno_on_a_grid_finer_than_dt() -> None:
    """Zeno-freeness is a claim about the continuous-time rule (docs/choices.md, "Why no Zeno
    behaviour"): within one branch of (20) a new event needs |m| to grow from 0 to at least
    min(s1, s2), so t_{k+1} - t_k >= min(s1, s2) / L with L the largest rate of m. At the
    paper's dt the minimum inter-event interval is one step in every channel, so the rule is
    evaluated here on grids 40x and 100x finer over the stiffest part of the run (the first
    0.2 s, where u_bar moves at up to ~30 m/s^3):

    * the event count converges as the grid is refined (Zeno behaviour would make it grow
      like 1/dt): within 20 % between dt = 2.5e-4 s and 1e-4 s, per channel;
    * at dt = 1e-4 s no two consecutive events of a channel in the same branch are closer
      than 0.3 ms (3 steps; measured 0.4 ms), above min(s1, s2) / L for the rate L of the
      candidate measured on the same grid;
    * the only closer pairs are an event that moves |u_eq| across chi followed at once by
      the other branch's candidate (the rule switches formula), a bounded handful.
    """
    runs = {}
    for dt in (2.5e-4, 1e-4):
        runs[dt] = simulate(paper_config(f"simulation.dt={dt}", "simulation.duration=0.2"),
                            progress=False, signals=("varpi", "u_eq"))
    coarse, fine = runs[2.5e-4], runs[1e-4]
    n_coarse, n_fine = coarse.fired.sum(axis=0), fine.fired.sum(axis=0)
    assert np.all(np.abs(n_fine - n_coarse) <= 0.2 * n_coarse), (n_coarse, n_fine)
    assert n_fine.min() > 50  # the window is busy: the claim is tested where it is hard
    dt = 1e-4
    # the candidate's largest rate between events, on the fine grid (m/s^3)
    varpi = fine.signals["varpi"]
    same_branch = fine.relative[1:] == fine.relative[:-1]
    rate = np.abs(np.diff(varpi, axis=0))[same_branch].max() / dt
    s_min = min(paper_config().trigger.s1, paper_config().trigger.s2)
    assert 5.0 < rate < 100.0, rate  # bounded: it does not grow like 1/dt
    for i in range(fine.fired.shape[1]):
        for j in range(5):
            ks = np.flatnonzero(fine.fired[:, i, j])
            gaps = np.diff(ks) * dt
            switch = fine.relative[ks[1:], i, j] != fine.relative[ks[:-1], i, j]
            assert gaps[~switch].min() >= max(3 * dt, s_min / rate) - 1e-12, (i, j)
            assert switch.sum() <= 10, (i, j, int(switch.sum()))


def test_first_step_fires_every_channel() -> None:
    r = simulate(paper_config("simulation.duration=1.0"), progress=False)
    assert r.fired[0].all()
    assert r.sent[0].all()


def test_followers_together_equal_followers_alone() -> None:
    """Vectorising across followers changes nothing: the ROS nodes run one follower each."""
    cfg = paper_config("simulation.duration=5.0")
    both = simulate(cfg, progress=False)
    sc = build_scenario(cfg)
    for i in range(sc.n):
        alone = simulate(sc.rows(i), progress=False)
        np.testing.assert_array_equal(alone.fired[:, 0], both.fired[:, i])
        np.testing.assert_allclose(alone.eta[:, 0], both.eta[:, i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(alone.signals["u_eq"][:, 0], both.signals["u_eq"][:, i],
                                   rtol=0, atol=1e-12)


def test_sixty_four_followers_are_practical() -> None:
    base = load_config(PAPER)
    offs = [f"{{name: f{i}, offset: [{3 * np.cos(i):.3f}, {3 * np.sin(i):.3f}, {i % 4}, 0, 0],"
            f" kappa1: 2.0, kappa2: 2.0, initial_error: [0.3, -0.2, 0.1, 0.05, 0.05]}}"
            for i in range(64)]
    cfg = load_config(PAPER, ["followers=[" + ", ".join(offs) + "]", "simulation.duration=5.0"])
    assert len(cfg.followers) == 64 and base.simulation.dt == cfg.simulation.dt
    r = simulate(cfg, progress=False, signals=("e1", "e2"))
    assert r.steps_done == 500 and r.violations == []
    assert r.fired.shape == (500, 64, 5)


@pytest.mark.slow
def test_channels_transport_is_close_to_wrench_transport() -> None:
    """Holding u_eq instead of the body wrench changes counts and errors only slightly."""
    w = run_metrics(paper_run("simulation.duration=60.0"))
    c = run_metrics(paper_run("simulation.duration=60.0", "transport.mode=channels"))
    for mw, mc in zip(w, c, strict=True):
        tot_w, tot_c = sum(mw.channel_updates), sum(mc.channel_updates)
        assert abs(tot_w - tot_c) / tot_w < 0.03, (tot_w, tot_c)
        assert max(mc.tail_rms_e1) < 0.01


def test_broken_barrier_stops_with_a_message_or_saturates_without_nan() -> None:
    """An unmeasured 6 m/s initial surge: the estimate v_hat reaches it before the controller
    brakes, so |e2| crosses kappa2 = 1 of follower 2 (a violation the theory excludes only
    for admissible initial states)."""
    broken = ("followers[1].initial_velocity=[6, 0, 0, 0, 0]", "simulation.duration=10.0")
    stop = simulate(paper_config(*broken), progress=False)
    assert stop.stop_reason is not None and "barrier crossed" in stop.stop_reason
    v = stop.violations[0]
    assert (v.follower, v.channel, v.error) == ("auv2", 0, 2)
    assert v.step == stop.steps_done and abs(v.value) >= v.kappa == 1.0
    assert np.isfinite(stop.signals["u_bar"][: stop.steps_done + 1]).all()
    sat = simulate(paper_config(*broken, "controller.on_violation=saturate"), progress=False)
    assert sat.stop_reason is None and sat.steps_done == 1000
    assert len(sat.violations) > 0 and sat.violations[0] == v
    for name in ("u_bar", "u_eq", "e2", "tau"):
        assert np.isfinite(sat.signals[name]).all(), name
    # the summary says what happened: a stopped run is not complete and says why; a long
    # list of violations is cut at the first 100
    stopped = summary_dict(stop, run_metrics(stop))
    assert stopped["completed"] is False and stopped["steps"] == stop.steps_done
    assert stopped["stop_reason"] == stop.stop_reason
    assert [tuple(v.values()) for v in stopped["violations"]] == [
        tuple(v.__dict__.values()) for v in stop.violations]
    doc = summary_dict(sat, run_metrics(sat))
    assert len(sat.violations) > 100 and len(doc["violations"]) == 100
    assert doc["violations"][0] == v.__dict__ and doc["completed"] is True
    assert doc["stop_reason"] is None and doc["transport"] == "wrench"
    # it recovers: the last second is back inside both barriers
    m = run_metrics(sat)[1]
    assert m.constraint_violations == len([w for w in sat.violations if w.follower == "auv2"])
    assert np.all(np.abs(sat.signals["e2"][-100:, 1]) < 1.0)


def test_summary_json_has_the_promised_shape(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    rc = main(["simulate", str(PAPER), "--steps", "500", "--summary-json", str(out),
               "--no-progress"])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["steps"] == 500 and doc["dt"] == 0.01
    assert doc["trigger"] == "switching" and doc["observer"] == "rsdaso"
    assert doc["transport"] == "wrench" and doc["completed"] is True  # --steps sets T
    assert doc["stop_reason"] is None and doc["violations"] == []
    assert isinstance(doc["wall_s"], float) and doc["wall_s"] > 0
    assert [f["name"] for f in doc["followers"]] == ["auv1", "auv2"]
    for f in doc["followers"]:
        for key in ("channel_updates", "tail_rms_e1", "max_abs_e1_over_kappa",
                    "max_abs_e2_over_kappa", "min_inter_event_s"):
            assert len(f[key]) == 5, key
        assert all(isinstance(u, int) for u in f["channel_updates"])
        assert isinstance(f["wrench_messages"], int)
        assert isinstance(f["constraint_violations"], int)
        assert all(isinstance(v, float) for v in f["tail_rms_e1"])


def test_batch_rows_equal_individual_runs_across_trigger_modes() -> None:
    """A batch (scenarios stacked as rows, one mode per row) gives each scenario's own run."""
    from auv_formation.engine import simulate_batch

    modes = ("switching", "relative", "fixed", "synchronous", "time")
    cfgs = [paper_config("simulation.duration=4.0", f"trigger.mode={m}", "trigger.s1=0.02")
            for m in modes]
    batch, slices = simulate_batch(cfgs, progress=False, signals=("e1", "varpi", "u_eq"))
    assert batch.trigger == "mixed" and batch.fired.shape == (400, 10, 5)
    for cfg, sl in zip(cfgs, slices, strict=True):
        alone = simulate(cfg, progress=False)
        np.testing.assert_array_equal(batch.fired[:, sl], alone.fired)
        np.testing.assert_array_equal(batch.relative[:, sl], alone.relative)
        np.testing.assert_allclose(batch.signals["varpi"][:, sl], alone.signals["varpi"],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.signals["u_eq"][:, sl], alone.signals["u_eq"],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.signals["e1"][:, sl], alone.signals["e1"],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.eta[:, sl], alone.eta, rtol=0, atol=1e-12)


def test_batch_refuses_scenarios_that_cannot_share_a_run() -> None:
    from auv_formation.engine import simulate_batch

    with pytest.raises(ValueError, match="'observer'"):
        simulate_batch([paper_config("simulation.duration=1.0"),
                        paper_config("simulation.duration=1.0", "observer.kind=fdo")])
