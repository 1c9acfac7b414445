<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="wetcell gate" tests="7" failures="0" errors="0" time="0.000">
  <testsuite name="wetcell gate" tests="7" failures="0" errors="0" time="0.000">
    <testcase name="native/profile/0nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/0nl/torque_nm: 6.477145699581812e-4 N m (s.e. 4.2028401305300946e-5), golden 6.163019417154274e-4 N m, difference 3.14126282427538e-5, tolerance 1.2608520391590284e-4</system-out>
    </testcase>
    <testcase name="native/profile/20nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/20nl/torque_nm: 1.0190567608548426e-3 N m (s.e. 6.543794066127537e-5), golden 9.698978500129164e-4 N m, difference 4.915891084192618e-5, tolerance 1.4230935447545883e-4</system-out>
    </testcase>
    <testcase name="native/profile/200nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/200nl/torque_nm: 1.1543801722071975e-3 N m (s.e. 2.5217131981802883e-5), golden 1.199488814550013e-3 N m, difference 4.510864234281552e-5, tolerance 1.1913083127419025e-4</system-out>
    </testcase>
    <testcase name="native/profile/T0" classname="golden.smoke" time="0.000">
      <system-out>native/profile/T0: 6.73877034990952e-4 N m (s.e. 7.722677826237415e-5), golden 6.43919929641594e-4 N m, difference 2.995710534935798e-5, tolerance 1.978989933008312e-4</system-out>
    </testcase>
    <testcase name="native/profile/b" classname="golden.smoke" time="0.000">
      <system-out>native/profile/b: 8.355997940007406e-1 N (s.e. 1.5965873796524635e-1), golden 9.846143475462205e-1 N, difference 1.4901455354547988e-1, tolerance 4.699194843818636e-1</system-out>
    </testcase>
    <testcase name="native/profile/c0" classname="golden.smoke" time="0.000">
      <system-out>native/profile/c0: 2.9376159417170444e0 Pa (s.e. 2.4706032660855954e0), golden -1.2876612198786237e0 Pa, difference 4.225277161595669e0, tolerance 1.679826617118035e1</system-out>
    </testcase>
    <testcase name="native/profile/a" classname="golden.smoke" time="0.000">
      <system-out>native/profile/a: -1.1717402352898604e4 Pa/m (s.e. 7.90886772977504e3), golden -2.006638660540255e3 Pa/m, difference 9.710763692358349e3, tolerance 5.916042306540451e4</system-out>
    </testcase>
  </testsuite>
</testsuites>
