# @package _global_
# TOG at scale=default: conf/tog.yaml's own sizes (learns on 2 CPU cores in about 30 minutes).
# A scale without a file here (scale=medium is chapter 5's) is refused: "Could not find 'tog_sizes/medium'".
