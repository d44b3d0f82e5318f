filter:
  particles: 200
#--set
filter.filter=sir
cues.cues=[ed, sd]
run.threads=1
