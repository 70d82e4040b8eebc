# Reads the summary of `cred run` (tools/cred.cc) and prints one line:
#   ms_per_round planning_ms queueing_ms messages_ms queueing_% messages_%
# the last five per round, "-" when the session planned locally. Exits 1 when
# there is no summary (the session failed). Used by tools/bench-pipeline.sh
# and tools/bench-scaling.sh.
# With -v ms=X, X is the round time printed (a finer one than the summary's).
/ms per round\)/ { sub(/.*\(/, ""); round = ms != "" ? ms : $1 }
/^Per round:/ {
  # Fields by position: keep in step with the printf in tools/cred.cc.
  planning = $10; queueing = $20; messages = $29; queue_share = $35; message_share = $37
  sub(/%,?$/, "", queue_share); sub(/%$/, "", message_share)
}
END {
  if (round == "") exit 1
  if (planning == "") planning = queueing = messages = queue_share = message_share = "-"
  print round, planning, queueing, messages, queue_share, message_share
}
