# Sourced by the GPU scripts: `watch_peak FILE` keeps the card's peak memory.used (MiB), polled
# once a second, in FILE until the caller runs `kill $peak_pid`.
watch_peak() {
  echo 0 > "$1"
  ( peak=0; while true; do m=$(nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits | head -1)
    [ "$m" -gt "$peak" ] && peak=$m && echo "$peak" > "$1"; sleep 1; done ) &
  peak_pid=$!
}
