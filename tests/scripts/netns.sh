#!/bin/bash
# Runs "$@" in a private network namespace that has only loopback (with multicast for DDS
# discovery), so no test traffic can reach a real interface. Needs root (as .ci/run has).
exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"' netns "$@"
