<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="wetcell gate" tests="7" failures="0" errors="0" time="0.000">
  <testsuite name="wetcell gate" tests="7" failures="0" errors="0" time="0.000">
    <testcase name="native/profile/0nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/0nl/torque_nm: 6.477145699581812e-4 N m (s.e. 4.2028401305300946e-5), golden 6.163019417154274e-4 N m, difference 3.14126282427538e-5, tolerance 1.2608520391590284e-4</system-out>
    </testcase>
    <testcase name="native/profile/20nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/20nl/torque_nm: 1.0190567608548426e-3 N m (s.e. 6.143488523825546e-5), golden 9.698978500129164e-4 N m, difference 4.915891084192618e-5, tolerance 1.4230935447545883e-4</system-out>
    </testcase>
    <testcase name="native/profile/200nl/torque_nm" classname="golden.smoke" time="0.000">
      <system-out>native/profile/200nl/torque_nm: 1.1543801722071975e-3 N m (s.e. 1.861873692538025e-5), golden 1.199488814550013e-3 N m, difference 4.510864234281552e-5, tolerance 1.1913083127419025e-4</system-out>
    </testcase>
    <testcase name="native/profile/T0" classname="golden.smoke" time="0.000">
      <system-out>native/profile/T0: 6.773015877442443e-4 N m (s.e. 8.150651122959012e-5), golden 6.43919929641594e-4 N m, difference 3.3381658102650254e-5, tolerance 1.978989933008312e-4</system-out>
    </testcase>
    <testcase name="native/profile/b" classname="golden.smoke" time="0.000">
      <system-out>native/profile/b: 8.243936579060029e-1 N (s.e. 1.5663982812728786e-1), golden 9.846143475462205e-1 N, difference 1.6022068964021752e-1, tolerance 4.699194843818636e-1</system-out>
    </testcase>
    <testcase name="native/profile/c0" classname="golden.smoke" time="0.000">
      <system-out>native/profile/c0: -3.954951381135601e0 Pa (s.e. 5.599422057060117e0), golden -1.2876612198786237e0 Pa, difference 2.6672901612569775e0, tolerance 1.679826617118035e1</system-out>
    </testcase>
    <testcase name="native/profile/a" classname="golden.smoke" time="0.000">
      <system-out>native/profile/a: -1.4433364377319183e3 Pa/m (s.e. 1.9720141021801504e4), golden -2.006638660540255e3 Pa/m, difference 5.633022228083366e2, tolerance 5.916042306540451e4</system-out>
    </testcase>
  </testsuite>
</testsuites>
