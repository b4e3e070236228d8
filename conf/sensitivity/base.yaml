# @package _global_
# The model's defaults (the reference point of every sensitivity curve).
tag: base
