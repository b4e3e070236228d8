# Episode logs without the full-rate /world/state: the summary, the weight, decision and reward events and
# the poses -- everything the report, the run catalog and the claims read -- in a tenth of the bytes or
# less. The same results as record=mcap (record.state is not part of an episode's identity); replay says to
# rerun an episode with record=mcap to see it step by step. pipelines.paper --powered's extension jobs use it.
format: mcap
state: false
