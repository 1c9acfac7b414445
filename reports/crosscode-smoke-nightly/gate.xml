<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="wetcell gate" tests="40" failures="0" errors="0" time="0.000">
  <testsuite name="wetcell gate" tests="40" failures="0" errors="0" time="0.000">
    <testcase name="T(0 nl, profile laws): native vs liggghts" classname="verdict.codes" time="0.000">
      <system-out>T(0 nl, profile laws): native vs liggghts: Agrees, ratio -0.0182 with 90 % CI [-0.1132, 0.0769], margin 0.15</system-out>
    </testcase>
    <testcase name="T(20 nl, profile laws): native vs liggghts" classname="verdict.codes" time="0.000">
      <system-out>T(20 nl, profile laws): native vs liggghts: Agrees, ratio 0.0233 with 90 % CI [-0.0263, 0.0729], margin 0.15</system-out>
    </testcase>
    <testcase name="T(200 nl, profile laws): native vs liggghts" classname="verdict.codes" time="0.000">
      <system-out>T(200 nl, profile laws): native vs liggghts: Agrees, ratio -0.0020 with 90 % CI [-0.0473, 0.0433], margin 0.15</system-out>
    </testcase>
    <testcase name="T(0 nl, yade laws): yade vs native" classname="verdict.codes" time="0.000">
      <system-out>T(0 nl, yade laws): yade vs native: Agrees, ratio 0.0279 with 90 % CI [-0.0542, 0.1100], margin 0.15</system-out>
    </testcase>
    <testcase name="T(20 nl, yade laws): yade vs native" classname="verdict.codes" time="0.000">
      <system-out>T(20 nl, yade laws): yade vs native: Agrees, ratio -0.0080 with 90 % CI [-0.0636, 0.0477], margin 0.15</system-out>
    </testcase>
    <testcase name="T(200 nl, yade laws): yade vs native" classname="verdict.codes" time="0.000">
      <system-out>T(200 nl, yade laws): yade vs native: Agrees, ratio 0.0166 with 90 % CI [-0.0238, 0.0571], margin 0.15</system-out>
    </testcase>
    <testcase name="liggghts/profile/0nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/0nl/torque_nm night 2026-12-14: 6.488985586040905e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/20nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/20nl/torque_nm night 2026-12-14: 8.957258218509331e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/200nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/200nl/torque_nm night 2026-12-14: 1.2357257959309815e-3 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/0nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/0nl/torque_nm night 2026-12-14: 6.372248161447947e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/20nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/20nl/torque_nm night 2026-12-14: 9.168363573425333e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/200nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/200nl/torque_nm night 2026-12-14: 1.2332582121055906e-3 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/0nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/0nl/torque_nm night 2026-12-14: 6.160920839588697e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/20nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/20nl/torque_nm night 2026-12-14: 8.929893976407173e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/200nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/200nl/torque_nm night 2026-12-14: 1.1878640078792268e-3 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/0nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/0nl/torque_nm night 2026-12-14: 6.335063774830054e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/20nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/20nl/torque_nm night 2026-12-14: 8.859174482550001e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/200nl/torque_nm" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/200nl/torque_nm night 2026-12-14: 1.2077897723059502e-3 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/T0" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/T0 night 2026-12-14: 6.368847000332561e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/b" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/b night 2026-12-14: 1.0191000030022006e0 N; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/c0" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/c0 night 2026-12-14: -6.2079958083339495e0 Pa; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="liggghts/profile/a" classname="history.crosscode-smoke" time="0.000">
      <system-out>liggghts/profile/a night 2026-12-14: 1.772534596481726e4 Pa/m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/T0" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/T0 night 2026-12-14: 6.390127264987748e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/b" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/b night 2026-12-14: 1.018702217533003e0 N; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/c0" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/c0 night 2026-12-14: -6.180763260714382e0 Pa; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/profile/a" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/profile/a night 2026-12-14: 1.7338813246831043e4 Pa/m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/T0" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/T0 night 2026-12-14: 6.244919451381117e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/b" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/b night 2026-12-14: 9.747724082385149e-1 N; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/c0" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/c0 night 2026-12-14: -1.7304811571359227e0 Pa; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="native/yade/a" classname="history.crosscode-smoke" time="0.000">
      <system-out>native/yade/a night 2026-12-14: 1.042626758160788e4 Pa/m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/T0" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/T0 night 2026-12-14: 6.305430179889796e-4 N m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/b" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/b night 2026-12-14: 9.833700172440956e-1 N; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/c0" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/c0 night 2026-12-14: -5.262917229339327e0 Pa; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="yade/yade/a" classname="history.crosscode-smoke" time="0.000">
      <system-out>yade/yade/a night 2026-12-14: 1.4936468705470726e4 Pa/m; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(0_nl,_profile_laws):_native_vs_liggghts/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(0_nl,_profile_laws):_native_vs_liggghts/ratio night 2026-12-14: -1.8153378888048077e-2 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(20_nl,_profile_laws):_native_vs_liggghts/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(20_nl,_profile_laws):_native_vs_liggghts/ratio night 2026-12-14: 2.3293584886553982e-2 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(200_nl,_profile_laws):_native_vs_liggghts/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(200_nl,_profile_laws):_native_vs_liggghts/ratio night 2026-12-14: -1.9988657823290334e-3 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(0_nl,_yade_laws):_yade_vs_native/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(0_nl,_yade_laws):_yade_vs_native/ratio night 2026-12-14: 2.787182292788967e-2 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(20_nl,_yade_laws):_yade_vs_native/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(20_nl,_yade_laws):_yade_vs_native/ratio night 2026-12-14: -7.950893440017414e-3 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
    <testcase name="codes/T(200_nl,_yade_laws):_yade_vs_native/ratio" classname="history.crosscode-smoke" time="0.000">
      <system-out>codes/T(200_nl,_yade_laws):_yade_vs_native/ratio night 2026-12-14: 1.6634928295175582e-2 1; no band yet (no golden value, fewer than 3 earlier nights)</system-out>
    </testcase>
  </testsuite>
</testsuites>
