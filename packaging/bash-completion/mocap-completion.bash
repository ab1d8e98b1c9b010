# bash completion for mocap, mocapctl and mocapd: installed once under each command's name in
# bash-completion's completions folder. It reads the program's own --help (CLI11's layout), so it
# completes whatever options and subcommands the installed program has: subcommand names,
# --options, the choices of an option such as `--log-level TEXT:{trace,debug,...}`, and file
# names for everything else (ASF/AMC files, --config FILE, --rig FILE, --out DIR).

# An option line of CLI11's help: "  -h,--help   ..." or "  --server TEXT=...", names first.
_mocap_completion_option_line='^ {2,4}(-[^ ]+)'

# The option names of a --help text: every -x / --long at the start of an option line.
_mocap_completion_options() {
  local line name
  while IFS= read -r line; do
    [[ $line =~ $_mocap_completion_option_line ]] || continue
    local IFS=,
    for name in ${BASH_REMATCH[1]}; do
      [[ $name == -* ]] && printf '%s\n' "$name"
    done
  done <<<"$1"
}

# The subcommand names listed under "Subcommands:" in a --help text.
_mocap_completion_subcommands() {
  local line in_list=0 entry='^  ([a-z][a-z0-9_-]*)'
  while IFS= read -r line; do
    if [[ $line == "Subcommands:" ]]; then
      in_list=1
    elif ((in_list)) && [[ $line =~ $entry ]]; then
      printf '%s\n' "${BASH_REMATCH[1]}"
    elif ((in_list)) && [[ -z $line ]]; then
      in_list=0
    fi
  done <<<"$1"
}

# What option OPTION takes, from its help line: the choices of `TEXT:{a,b}` one a line, "FILE"
# for a value without choices, nothing for a flag.
_mocap_completion_option_value() {
  local help=$1 option=$2 line names rest spec
  local value_type='^ ([^ ]+)' choices='\{([^}]*)\}'
  while IFS= read -r line; do
    [[ $line =~ $_mocap_completion_option_line ]] || continue
    names=${BASH_REMATCH[1]}
    [[ ,$names, == *",$option,"* ]] || continue
    rest=${line#*"$names"}
    # A value-taking option has its value's type right after one space; a flag has padding.
    [[ $rest =~ $value_type ]] || return 0
    spec=${BASH_REMATCH[1]}
    if [[ $spec =~ $choices ]]; then
      local IFS=,
      printf '%s\n' ${BASH_REMATCH[1]}
    else
      printf 'FILE\n'
    fi
    return 0
  done <<<"$help"
}

_mocap_complete() {
  local program=${COMP_WORDS[0]} cur=${COMP_WORDS[COMP_CWORD]} prev=""
  ((COMP_CWORD > 0)) && prev=${COMP_WORDS[COMP_CWORD - 1]}
  # `--opt=value`: readline splits at '=', so the option is one word further back.
  if [[ $cur == "=" ]]; then
    cur=""
  elif [[ $prev == "=" ]] && ((COMP_CWORD > 1)); then
    prev=${COMP_WORDS[COMP_CWORD - 2]}
  fi
  COMPREPLY=()
  command -v "$program" >/dev/null 2>&1 || return 0

  local help subcommands subcommand="" i
  help=$("$program" --help 2>/dev/null)
  subcommands=$(_mocap_completion_subcommands "$help")
  for ((i = 1; i < COMP_CWORD; i++)); do
    if [[ -n $subcommands ]] && grep -qxF -- "${COMP_WORDS[i]}" <<<"$subcommands"; then
      subcommand=${COMP_WORDS[i]}
      help=$("$program" "$subcommand" --help 2>/dev/null)
      break
    fi
  done

  if [[ $prev == -* ]]; then
    local value
    value=$(_mocap_completion_option_value "$help" "$prev")
    if [[ $value == FILE ]]; then
      return 0  # file names (complete -o default), or free text
    elif [[ -n $value ]]; then
      mapfile -t COMPREPLY < <(compgen -W "$value" -- "$cur")
      return 0
    fi
  fi
  if [[ $cur == -* ]]; then
    mapfile -t COMPREPLY < <(compgen -W "$(_mocap_completion_options "$help")" -- "$cur")
  elif [[ -z $subcommand && -n $subcommands ]]; then
    mapfile -t COMPREPLY < <(compgen -W "$subcommands" -- "$cur")
  fi
  # Otherwise nothing: readline's file name completion (complete -o default).
}

complete -o default -F _mocap_complete mocap mocapctl mocapd
