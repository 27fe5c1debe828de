#!/bin/sh
# docs/security.md: legik and legikd start no processes. Fails listing every call of system,
# popen, exec*, fork or posix_spawn in the sources. Usage: no_shell_outs.sh SOURCE_DIR
cd "$1" || exit 2
pattern='\b(system|popen|execl|execlp|execle|execv|execve|execvp|execvpe|fork|vfork|posix_spawnp?)[[:space:]]*\('
if grep -rnE "$pattern" --include='*.cpp' --include='*.hpp' protocol solver config server tools; then
  echo "shell-out found (see docs/security.md)" >&2
  exit 1
fi
echo "no shell-outs in protocol/ solver/ config/ server/ tools/"
