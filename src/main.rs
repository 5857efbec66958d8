//! The `dembreak` executable: the command line is [`dembreak::cli`] (parse, dispatch, render,
//! exit status: 0 success, 1 a simulation failed or stopped on an error, 2 bad input or a
//! refused folder).

fn main() -> std::process::ExitCode {
    dembreak::cli::main()
}
