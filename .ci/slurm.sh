#!/usr/bin/env bash
# Single-node Slurm on localhost for CI. Usage: slurm.sh install|up|down|clean
set -euo pipefail
H=$(hostname -s)
CONF=/etc/slurm/slurm.conf

install_pkgs() {
  export DEBIAN_FRONTEND=noninteractive
  # keep package scripts from starting munge/slurm via init.d (no systemd here)
  local prc=/usr/sbin/policy-rc.d made=
  if [ ! -e $prc ]; then printf '#!/bin/sh\nexit 101\n' > $prc; chmod +x $prc; made=1; fi
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
  [ -z "$made" ] || rm -f $prc
}

write_conf() {
  cat > "$CONF" <<CONF
ClusterName=ci
SlurmctldHost=${H}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=/var/log/slurm/jobcomp.log
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MailProg=/bin/true
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=${H} NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
}

up() {
  write_conf
  [ -s /etc/munge/munge.key ] || runuser -u munge -- mungekey --create
  install -d -o munge -g munge -m 0755 /run/munge
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    runuser -u munge -- /usr/sbin/munged        # forks; pid in /run/munge/munged.pid
  fi
  for i in $(seq 50); do munge -n >/dev/null 2>&1 && break; sleep 0.1; done
  rm -rf /var/spool/slurmctld /var/spool/slurmd
  install -d -m 0755 /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  /usr/sbin/slurmctld                              # forks; pid in /run/slurmctld.pid
  /usr/sbin/slurmd                                 # forks; pid in /run/slurmd.pid
  for i in $(seq 100); do
    [ "$(sinfo -h -n "$H" -o %T 2>/dev/null)" = idle ] && return 0; sleep 0.2
  done
  echo "slurm node did not become idle" >&2; sinfo -N -l >&2 || true
  tail -n 30 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2; return 1
}

killpid() { # $1 = pidfile; TERM, wait up to 10 s, then KILL
  [ -s "$1" ] || return 0
  local p; p=$(cat "$1")
  kill -0 "$p" 2>/dev/null || { rm -f "$1"; return 0; }
  kill -TERM "$p"
  for i in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.2; done
  kill -0 "$p" 2>/dev/null && kill -KILL "$p" || true
  rm -f "$1"
}

down() {
  scancel --user=root 2>/dev/null || true
  for i in $(seq 50); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  killpid /run/slurmd.pid
  killpid /run/slurmctld.pid
  killpid /run/munge/munged.pid
}

clean() { rm -rf /var/spool/slurmctld /var/spool/slurmd /var/log/slurm/*.log; }

case "${1:-}" in
  install) install_pkgs ;; up) up ;; down) down ;; clean) clean ;;
  *) echo "usage: $0 install|up|down|clean" >&2; exit 2 ;;
esac
