mod check;
mod sweep;
