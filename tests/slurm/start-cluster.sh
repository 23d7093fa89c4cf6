#!/usr/bin/env bash
# A one-node SLURM cluster on this Debian machine, to try and test navexp's cluster path
# (hydra/launcher=submitit_slurm) on a laptop or in CI. Needs root (or sudo).
#
#   tests/slurm/start-cluster.sh          install what is missing, configure, start; wait until up
#   tests/slurm/start-cluster.sh stop     stop what start started: slurmd, slurmctld, slurmdbd,
#                                         munged and MariaDB
#   tests/slurm/start-cluster.sh status   sinfo
#
# Idempotent: running it again on a running cluster changes nothing. One partition,
# "compute", holds this machine with all its CPUs. Job accounting runs (slurmdbd on a
# local MariaDB): submitit learns from sacct that a job was cancelled or timed out;
# without it a sweep would wait for ever on a job that is gone.
set -euo pipefail

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
CONF=/etc/slurm/slurm.conf
HOST=$(hostname -s)

stop() {
    for daemon in slurmd slurmctld slurmdbd munged; do
        $SUDO pkill -x "$daemon" 2>/dev/null || true
    done
    for _ in $(seq 50); do  # wait for them to exit, so that a start finds none
        pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || pgrep -x slurmdbd >/dev/null \
            || pgrep -x munged >/dev/null || return 0
        sleep 0.2
    done
}

stop_database() {
    $SUDO service mariadb stop >/dev/null 2>&1 || $SUDO pkill -x mariadbd 2>/dev/null || true
    for _ in $(seq 100); do pgrep -x mariadbd >/dev/null || return 0; sleep 0.2; done
    echo "mariadbd did not stop" >&2
    return 1
}

case "${1:-start}" in
    stop) stop; stop_database; exit 0 ;;
    status) exec sinfo ;;
    start) ;;
    *) echo "usage: $0 [start|stop|status]" >&2; exit 2 ;;
esac

PACKAGES="slurm-wlm slurmdbd munge mariadb-server"
if ! command -v slurmctld >/dev/null || ! command -v slurmdbd >/dev/null \
        || ! command -v munged >/dev/null || ! command -v mariadbd >/dev/null; then
    echo "installing $PACKAGES (Debian packages)"
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q $PACKAGES >/dev/null \
        || { $SUDO apt-get update -q >/dev/null && \
             $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q $PACKAGES >/dev/null; }
fi

CPUS=$(nproc)
MEM_MB=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))
WANT=$(cat <<CONFIG
# written by navexp tests/slurm/start-cluster.sh: a one-node cluster
ClusterName=navexp
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
KillWait=5
MinJobAge=30
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=compute Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONFIG
)
if [ ! -f "$CONF" ] || [ "$(cat "$CONF")" != "$WANT" ]; then
    stop  # a changed config needs fresh daemons
    $SUDO mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
    echo "$WANT" | $SUDO tee "$CONF" >/dev/null
fi

DBD_CONF=/etc/slurm/slurmdbd.conf
DBD_WANT=$(cat <<CONFIG
# written by navexp tests/slurm/start-cluster.sh: accounting in a local MariaDB
AuthType=auth/munge
DbdHost=localhost
SlurmUser=root
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass=navexp
StorageLoc=slurm_acct_db
PidFile=/run/slurmdbd.pid
LogFile=/var/log/slurm/slurmdbd.log
CONFIG
)
if [ ! -f "$DBD_CONF" ] || [ "$(cat "$DBD_CONF")" != "$DBD_WANT" ]; then
    stop
    echo "$DBD_WANT" | $SUDO tee "$DBD_CONF" >/dev/null
    $SUDO chmod 600 "$DBD_CONF"
fi

if [ ! -s /etc/munge/munge.key ]; then
    $SUDO mkdir -p /etc/munge
    $SUDO dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    $SUDO chmod 400 /etc/munge/munge.key
fi
$SUDO mkdir -p /run/munge /var/lib/munge /var/log/munge
if id munge >/dev/null 2>&1; then  # the package's user: munged refuses root without --force
    $SUDO chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
    pgrep -x munged >/dev/null || $SUDO runuser -u munge -- munged
else
    pgrep -x munged >/dev/null || $SUDO munged --force
fi
pgrep -x mariadbd >/dev/null || $SUDO service mariadb start >/dev/null
$SUDO mysql -e "CREATE DATABASE IF NOT EXISTS slurm_acct_db;
    CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY 'navexp';
    GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';"
pgrep -x slurmdbd >/dev/null || $SUDO slurmdbd
for _ in $(seq 30); do sacctmgr -n list cluster >/dev/null 2>&1 && break; sleep 1; done
sacctmgr -n list cluster format=cluster 2>/dev/null | grep -qw navexp \
    || $SUDO sacctmgr -i add cluster navexp >/dev/null
pgrep -x slurmctld >/dev/null || $SUDO slurmctld
pgrep -x slurmd >/dev/null || $SUDO slurmd

for _ in $(seq 60); do
    state=$(sinfo -h -N -o %t 2>/dev/null | head -n 1 || true)
    case "$state" in
        idle|mix|alloc) echo "slurm: node $HOST $state, partition compute, $CPUS CPUs"; exit 0 ;;
        down*|drain*|fail*) $SUDO scontrol update nodename="$HOST" state=resume 2>/dev/null || true ;;
    esac
    sleep 1
done
echo "slurm did not come up; see /var/log/slurm/" >&2
exit 1
