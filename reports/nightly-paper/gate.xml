<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="wetcell gate" tests="6" failures="0" errors="0" time="0.000">
  <testsuite name="wetcell gate" tests="6" failures="0" errors="0" time="0.000">
    <testcase name="native/profile/0nl/torque_nm" classname="golden.paper" time="0.000">
      <system-out>native/profile/0nl/torque_nm: 1.3451585119784926e-1 N m (s.e. 1.1418560014606042e-2), golden 1.3712077408285042e-1 N m, difference 2.604922885001165e-3, tolerance 3.866312172708199e-2</system-out>
    </testcase>
    <testcase name="native/profile/200nl/torque_nm" classname="golden.paper" time="0.000">
      <system-out>native/profile/200nl/torque_nm: 1.545882121264839e-1 N m (s.e. 5.997712806175491e-3), golden 1.4142336057703894e-1 N m, difference 1.3164851549444967e-2, tolerance 3.1843550546230705e-2</system-out>
    </testcase>
    <testcase name="mu (native profile laws) vs paper" classname="verdict.paper" time="0.000">
      <system-out>mu (native profile laws) vs paper: Inconclusive, ratio 0.8462 with 90 % CI [0.6903, 1.0021], margin 0.3</system-out>
    </testcase>
    <testcase name="c_prime (native profile laws) vs paper" classname="verdict.paper" time="0.000">
      <system-out>c_prime (native profile laws) vs paper: Inconclusive, ratio 1.1299 with 90 % CI [0.8780, 1.3818], margin 0.3</system-out>
    </testcase>
    <testcase name="native/profile/0nl/torque_nm" classname="history.paper" time="0.000">
      <system-out>native/profile/0nl/torque_nm night 2026-12-18: 1.3451585119784926e-1 N m inside [9.845765235576844e-2, 1.7578389580993242e-1] (golden value and tolerance)</system-out>
    </testcase>
    <testcase name="native/profile/200nl/torque_nm" classname="history.paper" time="0.000">
      <system-out>native/profile/200nl/torque_nm night 2026-12-18: 1.545882121264839e-1 N m inside [1.0957981003080824e-1, 1.7326691112326964e-1] (golden value and tolerance)</system-out>
    </testcase>
  </testsuite>
</testsuites>
