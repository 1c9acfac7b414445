<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="wetcell gate" tests="3" failures="0" errors="0" time="0.000">
  <testsuite name="wetcell gate" tests="3" failures="0" errors="0" time="0.000">
    <testcase name="T(0 nl, lammps laws): native vs lammps" classname="verdict.codes" time="0.000">
      <system-out>T(0 nl, lammps laws): native vs lammps: Agrees, ratio 0.0017 with 90 % CI [-0.1262, 0.1296], margin 0.15</system-out>
    </testcase>
    <testcase name="T(0 nl, profile laws): native vs liggghts" classname="verdict.codes" time="0.000">
      <system-out>T(0 nl, profile laws): native vs liggghts: Agrees, ratio -0.0078 with 90 % CI [-0.1488, 0.1332], margin 0.15</system-out>
    </testcase>
    <testcase name="T(0 nl, yade laws): yade vs native" classname="verdict.codes" time="0.000">
      <system-out>T(0 nl, yade laws): yade vs native: Agrees, ratio 0.0279 with 90 % CI [-0.0892, 0.1450], margin 0.15</system-out>
    </testcase>
  </testsuite>
</testsuites>
