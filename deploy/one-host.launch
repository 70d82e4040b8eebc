# The processes of a multi-process CRED session on one host, started in this
# order by deploy/launch.sh. One process per line: NAME COMMAND [ARGS...].
# A NAME ending in '*' is started WORKERS times, with ${I} = 0..WORKERS-1.
# Variables: ${BIN} (the build's executables), ${URL} (LCM URL), ${KEY} (the
# session key file, made by the launcher with mode 0600), ${DB},
# ${WORKERS}, ${I}, ${DOMAIN_ARGS}, ${COLLECTOR_ARGS} and ${RUN_ARGS} (the
# launcher's extra arguments: their domain flags for the workers, their
# --user web and web flags for the collector, all of them for `cred run`),
# ${PLAN_ARGS} and ${WORKER_PLAN_ARGS} (with --plan-port: the designer's and
# worker ${I}'s --plan-url; nothing without it).
recorder        ${BIN}/services/cred-recorder --lcm-url ${URL} --key-file ${KEY} --db ${DB}
belief-sampler  ${BIN}/services/cred-belief-sampler --lcm-url ${URL} --key-file ${KEY}
collector       ${BIN}/services/cred-preference-collector --lcm-url ${URL} --key-file ${KEY} ${COLLECTOR_ARGS}
worker*         ${BIN}/services/cred-planner-worker --lcm-url ${URL} --key-file ${KEY} --worker-id worker-${I} ${WORKER_PLAN_ARGS} ${DOMAIN_ARGS}
designer        ${BIN}/tools/cred run --transport udpm --lcm-url ${URL} --key-file ${KEY} --workers ${WORKERS} ${PLAN_ARGS} ${RUN_ARGS}
