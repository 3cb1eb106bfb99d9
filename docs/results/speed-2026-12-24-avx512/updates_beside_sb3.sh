#!/bin/sh
# piper bench updates beside SB3 at 1 and 2 threads, trainings paused.
cd "$(dirname "$0")/../../.."
# (trainings were paused with SIGSTOP here)
echo "load $(cat /proc/loadavg)"; lscpu | grep "Model name"; grep -o -m1 "avx512f" /proc/cpuinfo || echo "no avx512"
for T in 1 2; do
  echo "== threads $T"
  target/release/piper bench updates --configs sac64,sac256,tqc --repeats 3 --threads $T 2>/dev/null
  ${PYTHON:-python3} bench/sb3_update_speed.py --configs sac64,sac256,tqc --threads $T --repeats 3 --no-raw 2>&1 | grep -v Warn | tail -6
done
echo "load $(cat /proc/loadavg)"
# (and resumed with SIGCONT)
